"""Bodies of the state routes: a kind's states and its state graph (networkx node-link JSON)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from .common import KindOut, SignsOut

__all__ = ["StateItem", "StatesList", "StateGraph", "GraphAttrs", "GraphNode", "GraphLink"]


class StateItem(BaseModel):
    label: SignsOut
    size: int = Field(description="number of strata in the state")
    internal: bool
    self_loop: bool = Field(description="two adjacent strata share this state")
    degree: int = Field(description="adjacent states, self excluded")


class StatesList(BaseModel):
    n: int
    kind: KindOut
    description: str
    count: int = Field(description="every state of the kind (the page holds `states`)")
    offset: int = Field(default=0, description="index of the page's first state in label order")
    next_offset: int | None = Field(default=None, description="`offset` of the next page; null on the last")
    states: list[StateItem]


class GraphAttrs(BaseModel):
    """The graph's own attributes."""

    model_config = ConfigDict(extra="allow")

    n: int
    kind: KindOut


class GraphNode(BaseModel):
    """A state: its label (the node id), number of strata, and whether two adjacent strata share it."""

    model_config = ConfigDict(extra="allow")

    id: SignsOut = Field(description="the state's label")
    size: int = Field(description="number of strata in the state")
    self_loop: bool


class GraphLink(BaseModel):
    """Adjacent states (a self-loop when source = target)."""

    model_config = ConfigDict(extra="allow")

    source: SignsOut
    target: SignsOut
    weight: int = Field(description="the number of stratum adjacencies between the two states")


class StateGraph(BaseModel):
    """networkx node-link JSON (``links``); node ids are state labels."""

    model_config = ConfigDict(extra="allow")

    directed: bool
    multigraph: bool
    graph: GraphAttrs
    total_nodes: int = Field(description="every state of the kind (the page holds `nodes`)")
    total_links: int = Field(description="every link of the graph (the pages together hold each once)")
    offset: int = Field(default=0, description="index of the page's first node in label order")
    next_offset: int | None = Field(default=None, description="`offset` of the next page; null on the last")
    nodes: list[GraphNode]
    links: list[GraphLink]
