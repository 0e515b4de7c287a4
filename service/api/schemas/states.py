"""Bodies of the state routes: a kind's states and its state graph."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["StateItem", "StatesList", "StateGraph"]


class StateItem(BaseModel):
    label: str
    size: int = Field(description="number of strata in the state")
    internal: bool
    self_loop: bool = Field(description="two adjacent strata share this state")
    degree: int = Field(description="adjacent states, self excluded")


class StatesList(BaseModel):
    n: int
    kind: str
    description: str
    count: int
    states: list[StateItem]


class StateGraph(BaseModel):
    """networkx node-link JSON (``links``); node ids are state labels."""

    model_config = ConfigDict(extra="allow")

    directed: bool
    multigraph: bool
    graph: dict[str, Any]
    nodes: list[dict[str, Any]]
    links: list[dict[str, Any]]
