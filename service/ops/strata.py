"""Strata by their signs: the stratum and its neighbours (n = 8 through its orbit)."""

from __future__ import annotations

import numpy as np

from ..core.graph.atlas import alignment
from .base import ServiceBase

__all__ = ["StrataOps"]


class StrataOps(ServiceBase):
    def stratum(self, signs: str) -> dict:
        """The stratum with these signs: witness, degree, state labels (n = 8: its S_n orbit,
        the relabelling to the orbit's lowest member and the stabiliser's order)."""
        found = self._orbit_lookup(signs)
        if found is not None:
            return self._orbit_stratum_body(*found)
        atlas, index = self.lookup(signs)
        return self._stratum_body(atlas, index)

    def neighbors(self, signs: str) -> dict:
        """Every adjacent stratum with the crossed triple, its alignment and the wall witness."""
        found = self._orbit_lookup(signs)
        if found is not None:
            graph, code = found
            return {
                "signs": self._signs(code, graph.n),
                "neighbors": [
                    {
                        "signs": self._signs(nb["code"], graph.n),
                        "triple": nb["triple"],
                        "alignment": alignment(tuple(x - 1 for x in nb["triple"]), nb["middle"] - 1),
                        "witness": np.asarray(nb["wall"]).tolist(),
                    }
                    for nb in sorted(graph.neighbours(code), key=lambda x: x["code"])
                ],
            }
        atlas, index = self.lookup(signs)
        return {
            "signs": self._signs(atlas.codes[index], atlas.n),
            "neighbors": [
                {
                    "signs": self._signs(atlas.codes[nb.index], atlas.n),
                    "triple": [p + 1 for p in nb.triple],
                    "alignment": nb.alignment,
                    "witness": nb.witness.tolist(),
                }
                for nb in atlas.neighbors(index)
            ],
        }

