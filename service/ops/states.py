"""The states of a kind and their state graph."""

from __future__ import annotations

import numpy as np

from .base import ServiceBase, describe_kind

__all__ = ["StateOps"]


class StateOps(ServiceBase):
    def states(self, n: int, kind: str = "sn") -> dict:
        """Every state of a kind: label, size, internal, self-loop, state-graph degree."""
        atlas = self._kind(n, kind)
        g = atlas.state_graph(kind)
        labels = atlas.state_labels(kind)
        sizes = atlas.state_sizes(kind)
        internal = np.zeros(labels.size, dtype=bool)
        internal[atlas.state_of(kind)[atlas.internal]] = True
        return {
            "n": n,
            "kind": kind,
            "description": describe_kind(kind),
            "count": int(labels.size),
            "states": [
                {
                    "label": self._signs(c, n),
                    "size": int(sz),
                    "internal": bool(inside),
                    "self_loop": g.has_edge(c, c),
                    "degree": sum(1 for v in g.neighbors(c) if v != c),
                }
                for c, sz, inside in zip(labels.tolist(), sizes.tolist(), internal.tolist())
            ],
        }

    def state_graph(self, n: int, kind: str = "sn") -> dict:
        """The state graph as node-link JSON (networkx ``node_link_data``, key ``links``)."""
        return self._kind(n, kind).state_graph_node_link(kind)

