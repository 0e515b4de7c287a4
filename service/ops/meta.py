"""Version, build information, reproduced tables and limits."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from .. import __version__
from .base import ServiceBase

__all__ = ["MetaOps"]


class MetaOps(ServiceBase):
    def meta(self) -> dict:
        """Version, the store's build_info, the reproduced tables and the request limits."""
        from ..core.build.stratify import PAPER_TABLE1, PAPER_TABLE2

        tables = {}
        for n, atlas in self.atlases.items():
            s = atlas.strat
            row = {
                "mode": s.mode,
                "strata": s.n_strata,
                "adjacencies": s.n_edges,
                "degrees": s.degree_set(),
                "states": {k: int(np.unique(v).size) for k, v in s.states.items()},
            }
            if n in PAPER_TABLE1:
                strata, adj, degrees = PAPER_TABLE1[n]
                sn, sigma = PAPER_TABLE2[n]
                row["paper"] = {"strata": strata, "adjacencies": adj, "degrees": list(degrees), "sn": sn, "sigma": sigma}
            tables[str(n)] = row
        return {
            "version": __version__,
            "n_values": self.n_values,
            "store": self.build_info,
            "tables": tables,
            "limits": asdict(self.limits),
        }


