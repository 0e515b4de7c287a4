"""The states of a kind and their state graph, whole or one page of states at a time."""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInput
from .base import ServiceBase, describe_kind

__all__ = ["StateOps"]


def _page(total: int, offset: int, limit: int | None) -> tuple[int, int, int | None]:
    """(start, stop, next_offset) of a page of states in label order."""
    if isinstance(offset, bool) or not isinstance(offset, int) or offset < 0:
        raise InvalidInput(f"offset must be an integer >= 0; got {offset!r}")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise InvalidInput(f"limit must be an integer >= 1; got {limit!r}")
    stop = total if limit is None else min(total, offset + limit)
    start = min(offset, total)
    return start, stop, (stop if stop < total else None)


class StateOps(ServiceBase):
    def state_count(self, n: int, kind: str) -> int:
        """The number of states of a kind."""
        return int(self._kind(n, kind).state_labels(kind).size)

    def states(self, n: int, kind: str = "sn", offset: int = 0, limit: int | None = None) -> dict:
        """The states of a kind in label order (``limit`` of them from ``offset``; None: all):
        label, size, internal, self-loop, state-graph degree; ``count`` is every state."""
        atlas = self._kind(n, kind)
        g = atlas.state_graph(kind)
        labels = atlas.state_labels(kind)
        start, stop, after = _page(int(labels.size), offset, limit)
        sizes = atlas.state_sizes(kind)
        internal = np.zeros(labels.size, dtype=bool)
        internal[atlas.state_of(kind)[atlas.internal]] = True
        return {
            "n": n,
            "kind": kind,
            "description": describe_kind(kind),
            "count": int(labels.size),
            "offset": start,
            "next_offset": after,
            "states": [
                {
                    "label": self._signs(c, n),
                    "size": int(sz),
                    "internal": bool(inside),
                    "self_loop": g.has_edge(c, c),
                    "degree": sum(1 for v in g.neighbors(c) if v != c),
                }
                for c, sz, inside in zip(
                    labels[start:stop].tolist(), sizes[start:stop].tolist(), internal[start:stop].tolist()
                )
            ],
        }

    def state_graph(self, n: int, kind: str = "sn", offset: int = 0, limit: int | None = None) -> dict:
        """The state graph as node-link JSON (networkx ``node_link_data``, key ``links``); with
        ``offset``/``limit``, the nodes of that page of states (label order) and the links whose
        ``source`` (the lower label) is among them, so the pages together hold each link once."""
        atlas = self._kind(n, kind)
        whole = atlas.state_graph_node_link(kind)
        nodes, links = whole["nodes"], whole["links"]
        start, stop, after = _page(len(nodes), offset, limit)
        if start == 0 and after is None:
            page_links = links
        else:
            ordered, first = self._links_by_source(atlas, kind)
            page_links = ordered[first[start] : first[stop]]
        return {
            **{k: v for k, v in whole.items() if k not in ("nodes", "links")},
            "total_nodes": len(nodes),
            "total_links": len(links),
            "offset": start,
            "next_offset": after,
            "nodes": nodes[start:stop],
            "links": page_links,
        }

    @staticmethod
    def _links_by_source(atlas, kind: str) -> tuple[list, list[int]]:
        """(links grouped by source in node order, index of each node's first link), cached."""
        cache = atlas.__dict__.setdefault("_links_by_source", {})
        if kind not in cache:
            whole = atlas.state_graph_node_link(kind)
            where = {node["id"]: i for i, node in enumerate(whole["nodes"])}
            links = whole["links"]
            src = np.fromiter((where[link["source"]] for link in links), dtype=np.int64, count=len(links))
            order = np.argsort(src, kind="stable")  # networkx lists them so already: the identity
            if (order != np.arange(order.size)).any():
                links = [links[i] for i in order.tolist()]
            cache[kind] = (links, np.searchsorted(src[order], np.arange(len(where) + 1)).tolist())
        return cache[kind]
