"""What every operation shares: the loaded atlases, limits, lookups and the errors of ops."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb
from typing import Any, Mapping

import numpy as np

from ..core.geometry.chirotope import find_violation
from ..core.errors import ClothstrataError, InvalidInput, NotRealisable, PayloadTooLarge
from ..core.graph.atlas import Atlas, NotAStratum, internal_mask, link_sub_atlases
from ..core.graph.orbitgraph import OrbitGraph
from ..core.strata.model import KIND_DESCRIPTIONS, Stratification
from ..core.geometry.signs import encode, from_string, n_from_length, triples

__all__ = ["ServiceBase", "Limits", "NotStored", "PayloadTooLarge", "describe_kind", "DEGENERATE_LISTED", "listed_triples", "ORBIT_N_MAX"]

#: an answer lists at most this many degenerate triples per configuration or frame (each is a
#: ``0`` in its ``signs`` anyway; ``degenerate_count`` counts them all): with the sign budget
#: this bounds a classify answer (see the README's limits)
DEGENERATE_LISTED = 32


def listed_triples(mask, tri) -> list[list[int]]:
    """The first :data:`DEGENERATE_LISTED` triples (1-based) where ``mask`` is true."""
    return [[a + 1 for a in tri[t]] for t in np.flatnonzero(mask)[:DEGENERATE_LISTED].tolist()]


#: the largest n a store can hold (n = 8 by its S_n orbits)
ORBIT_N_MAX = 8


class NotStored(ClothstrataError, LookupError):
    """The store holds no stratification for this n (or no such stratum)."""


@dataclass(frozen=True)
class Limits:
    """Documented maxima of one request (the API answers 413 beyond them)."""

    max_points: int = 64
    max_configurations: int = 10_000
    max_vertices: int = 200_000
    max_meshes: int = 64
    max_consistent: int = 1_000
    max_samples: int = 100_000
    max_frames: int = 100_000
    max_signs: int = 4_000_000  # sum of C(n,3) over a request's configurations (the work and the answer)
    max_label_work: int = 50_000_000  # sum of n!*C(n,3) for S_n labels computed outside the store
    max_body_bytes: int = 16 * 1024 * 1024  # enforced by the HTTP layer
    deadline_ms: int = 30_000  # a request's work stops past it (HTTP: 504)
    max_orbit_expanded: int = 200_000  # strata one n = 8 shortest-path search may expand


def describe_kind(kind: str) -> str:
    """The text of :data:`KIND_DESCRIPTIONS` for a concrete kind name (``gamma_mn_4``...)."""
    if kind in KIND_DESCRIPTIONS:
        return KIND_DESCRIPTIONS[kind]
    base, _, m = kind.rpartition("_")
    template = KIND_DESCRIPTIONS.get(base + "_{m}", "")
    return template.replace("p1..pm", f"p1..p{m}").replace("(m,n)", f"({m},n)").replace("(n,m)", f"(n,{m})")


class ServiceBase:
    """Every query over a set of stratifications (one per n), loaded once."""

    def __init__(
        self,
        strata: Mapping[int, Stratification],
        build_info: Mapping[str, Any] | None = None,
        limits: Limits | None = None,
        orbit_strata: Mapping[int, Any] | None = None,
    ):
        if not strata:
            raise InvalidInput("a service needs at least one stratification")
        self.atlases = {int(n): Atlas(s) for n, s in sorted(strata.items())}
        link_sub_atlases(self.atlases)  # the n = 7 shortest-path bound from n = 6
        self.build_info = dict(build_info or {})
        self.limits = limits or Limits()
        #: the n held by their S_n orbits (n = 8), answered by relabelling
        self.orbit_graphs = {int(n): OrbitGraph(o) for n, o in sorted((orbit_strata or {}).items())}

    @classmethod
    def from_store(cls, url_or_path=None, limits: Limits | None = None) -> "ServiceBase":
        """Open the store read-only, verify it, load every n, close it."""
        from ..store.read import open_store

        reader = open_store(url_or_path, verify=False)
        try:
            reader.check()  # schema version, row counts, content sha256
            strata = {n: reader.load(n) for n in reader.n_values()}
            # witnesses, walls, relabellings and counts re-checked exactly; the build re-derived the orbits
            orbit_strata = {n: reader.load_orbits(n, complete=False) for n in reader.orbit_n_values()}
            info = reader.build_info()
        finally:
            reader.close()
        return cls(strata, info, limits, orbit_strata)

    @property
    def n_values(self) -> list[int]:
        return list(self.atlases)

    @property
    def n_max(self) -> int:
        return max(self.atlases)

    def atlas(self, n: int) -> Atlas:
        try:
            return self.atlases[n]
        except KeyError:
            raise NotStored(f"no stored stratification for n={n}; the store holds {self._held(n)}") from None

    def _held(self, n: int | None = None) -> str:
        """What the store holds, and for an ``n`` it could hold, how to build it."""
        ns = self.n_values
        held = f"n = {ns[0]}..{ns[-1]}" if ns == list(range(ns[0], ns[-1] + 1)) else "n in {" + ", ".join(map(str, ns)) + "}"
        if self.orbit_graphs:
            held += ", and by its S_n orbits " + ", ".join(f"n = {k}" for k in self.orbit_graphs)
        if n is not None and max([*ns, *self.orbit_graphs]) < n <= ORBIT_N_MAX:
            held += f" (build n = {n} with `clothstrata build --n-max {n}`)"
        return held

    def orbit_graph(self, n: int) -> OrbitGraph:
        """The n held by its orbits; NotStored (HTTP 404) saying how to build it otherwise."""
        try:
            return self.orbit_graphs[n]
        except KeyError:
            raise NotStored(f"no stored stratification for n={n}; the store holds {self._held(n)}") from None

    def _orbit_lookup(self, signs: str):
        """(graph, code) when the signs are of an n held by its orbits, else None."""
        s = from_string(signs)
        n = n_from_length(s.size)
        if n not in self.orbit_graphs:
            return None
        violation = find_violation(s)
        if violation is not None:
            raise NotRealisable(f"{signs} is no configuration of {n} points: {violation.message}",
                                violation.subset, violation.relation)
        return self.orbit_graphs[n], encode(s)

    def _orbit_stratum_body(self, graph, code: int) -> dict:
        st = graph.stratum(code)
        n = graph.n
        return {
            "n": n,
            "signs": self._signs(code, n),
            "minus_count": int(code).bit_count(),
            "degree": st["degree"],
            "internal": bool(internal_mask(np.asarray([code], dtype=np.int64), n)[0]),
            "witness": st["witness"].tolist(),
            "states": {"sn": self._signs(st["label"], n), "cyclic": self._signs(st["cyclic"], n)},
            "orbit": {
                "label": self._signs(st["label"], n),
                "relabelling": [x + 1 for x in st["perm"]],
                "stabiliser_order": st["stabiliser"],
                "size": st["orbit_size"],
            },
        }

    @staticmethod
    def _signs(code: int, n: int) -> str:
        return _code_string(int(code), comb(n, 3))

    def _states_of(self, atlas: Atlas, index: int) -> dict[str, str]:
        return {k: self._signs(v[index], atlas.n) for k, v in atlas.strat.states.items()}

    def _stratum_body(self, atlas: Atlas, index: int) -> dict:
        code = int(atlas.codes[index])
        return {
            "n": atlas.n,
            "signs": self._signs(code, atlas.n),
            "minus_count": code.bit_count(),
            "degree": atlas.degree(index),
            "internal": atlas.is_internal(index),
            "witness": np.asarray(atlas.strat.witnesses[index]).tolist(),
            "states": self._states_of(atlas, index),
        }

    def lookup(self, signs: str) -> tuple[Atlas, int]:
        """(atlas, index) of a ``+``/``-`` string; InvalidSigns, NotRealisable or NotStored."""
        s = from_string(signs)
        n = n_from_length(s.size)
        atlas = self.atlases.get(n)
        if atlas is not None:  # a stored stratum has a witness: no relation to check
            index = atlas.strat.index_of(encode(s))
            if index >= 0:
                return atlas, index
        violation = find_violation(s) if n <= 12 else None
        if violation is not None:
            raise NotRealisable(
                f"{signs} is no configuration of {n} points: {violation.message}",
                violation.subset,
                violation.relation,
            )
        if n not in self.atlases:
            raise NotStored(
                f"no stored stratum for n={n}: the store holds {self._held(n)}"
                + ("; the signs pass every 4- and 5-point relation" if n <= 12 else "")
            )
        atlas = self.atlases[n]
        index = atlas.strat.index_of(encode(s))
        if index < 0:
            raise NotAStratum(f"{signs} is not a stratum of the {atlas.strat.mode} store for n={n}")
        return atlas, index

    def _kind(self, n: int, kind: str) -> Atlas:
        atlas = self.atlas(n)
        if kind not in atlas.strat.states:
            raise InvalidInput(f"unknown state kind {kind!r} for n={n}; kinds: {', '.join(atlas.strat.states)}")
        return atlas

    @staticmethod
    def _code_for(signs: str, n: int, where: str) -> int:
        s = from_string(signs)
        if s.size != len(triples(n)):
            raise InvalidInput(f"{where}: {signs!r} has {s.size} signs; the source has n={n} ({len(triples(n))} signs)")
        return encode(s)



_TO_SIGNS = str.maketrans("01", "+-")


@lru_cache(maxsize=4096)
def _code_string(code: int, length: int) -> str:
    """The ``+``/``-`` string of a code (first sign = most significant bit)."""
    return format(code, f"0{length}b").translate(_TO_SIGNS)




def _corners_ok(corners, n_vertices: int) -> bool:
    try:
        c = [int(x) for x in corners]
    except (TypeError, ValueError):
        return False
    return len(c) == 4 and len(set(c)) == 4 and all(0 <= x < n_vertices for x in c)
