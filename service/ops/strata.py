"""Strata by their signs: the stratum and its neighbours."""

from __future__ import annotations

from .base import ServiceBase

__all__ = ["StrataOps"]


class StrataOps(ServiceBase):
    def stratum(self, signs: str) -> dict:
        """The stratum with these signs: witness, degree, state labels."""
        atlas, index = self.lookup(signs)
        return self._stratum_body(atlas, index)

    def neighbors(self, signs: str) -> dict:
        """Every adjacent stratum with the crossed triple, its alignment and the wall witness."""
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

