"""The query operations of clothstrata, in process: what the HTTP API serves, without HTTP.

A notebook opens the store once and asks the same questions the routes answer; every method
returns plain JSON-ready values (dicts, lists, strings, numbers) with the same shape as the API's
bodies, and raises the core's exceptions (``service.core.errors``, ``service.core.graph``) or
:class:`NotStored` / :class:`PayloadTooLarge` from here, which the API maps to problem+json.

>>> from service.ops import Service                                     # doctest: +SKIP
>>> svc = Service.from_store("data/clothstrata.sqlite")                 # doctest: +SKIP
>>> svc.classify([[0, 0], [4, 0], [4, 3], [0, 3]])["signs"]             # doctest: +SKIP
'++++'
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache
from math import comb
from typing import Any, Mapping, Sequence

import numpy as np

from . import __version__
from .core.chirotope import find_violation
from .core.errors import ClothstrataError, CoincidentPoints, InvalidInput, NotRealisable
from .core.graph import Atlas, NotAStratum, Path
from .core.mesh import M as MESH_M
from .core.mesh import distance_matrix, distribution, project
from .core.model import KIND_DESCRIPTIONS, Stratification
from .core.orientation import coincident_pairs, near_walls, orientation_signs
from .core.signs import (
    MAX_CODE_N,
    encode,
    encode_many,
    from_string,
    n_from_length,
    to_string,
    triples,
)
from .core.symmetry import sn_label

__all__ = ["Service", "Limits", "NotStored", "PayloadTooLarge", "describe_kind"]


class NotStored(ClothstrataError, LookupError):
    """The store holds no stratification for this n (or no such stratum)."""


class PayloadTooLarge(ClothstrataError):
    """A request beyond the documented limits (vertices, points, configurations)."""


@dataclass(frozen=True)
class Limits:
    """Documented maxima of one request (the API answers 413 beyond them)."""

    max_points: int = 64
    max_configurations: int = 10_000
    max_vertices: int = 200_000
    max_meshes: int = 64
    max_consistent: int = 1_000


def describe_kind(kind: str) -> str:
    """The text of :data:`KIND_DESCRIPTIONS` for a concrete kind name (``gamma_mn_4``...)."""
    if kind in KIND_DESCRIPTIONS:
        return KIND_DESCRIPTIONS[kind]
    base, _, m = kind.rpartition("_")
    template = KIND_DESCRIPTIONS.get(base + "_{m}", "")
    return template.replace("p1..pm", f"p1..p{m}").replace("(m,n)", f"({m},n)").replace("(n,m)", f"(n,{m})")


class Service:
    """Every query over a set of stratifications (one per n), loaded once."""

    def __init__(
        self,
        strata: Mapping[int, Stratification],
        build_info: Mapping[str, Any] | None = None,
        limits: Limits | None = None,
    ):
        if not strata:
            raise InvalidInput("a service needs at least one stratification")
        self.atlases = {int(n): Atlas(s) for n, s in sorted(strata.items())}
        self.build_info = dict(build_info or {})
        self.limits = limits or Limits()

    @classmethod
    def from_store(cls, url_or_path=None, limits: Limits | None = None) -> "Service":
        """Open the store read-only, verify it, load every n, close it."""
        from .store.read import open_store

        reader = open_store(url_or_path, verify=False)
        try:
            reader.check()  # schema version, row counts, content sha256
            strata = {n: reader.load(n) for n in reader.n_values()}
            info = reader.build_info()
        finally:
            reader.close()
        return cls(strata, info, limits)

    # ---- basics --------------------------------------------------------------------------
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
            raise NotStored(f"no stored stratification for n={n}; the store holds {self._held()}") from None

    def _held(self) -> str:
        ns = self.n_values
        if ns == list(range(ns[0], ns[-1] + 1)):
            return f"n = {ns[0]}..{ns[-1]}"
        return "n in {" + ", ".join(map(str, ns)) + "}"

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
            "internal": bool(atlas.internal[index]),
            "witness": np.asarray(atlas.strat.witnesses[index]).tolist(),
            "states": self._states_of(atlas, index),
        }

    # ---- strata --------------------------------------------------------------------------
    def lookup(self, signs: str) -> tuple[Atlas, int]:
        """(atlas, index) of a ``+``/``-`` string; InvalidSigns, NotRealisable or NotStored."""
        s = from_string(signs)
        n = n_from_length(s.size)
        violation = find_violation(s) if n <= 12 else None
        if violation is not None:
            raise NotRealisable(
                f"{signs} is no configuration of {n} points: {violation.message}",
                violation.subset,
                violation.relation,
            )
        if n not in self.atlases:
            raise NotStored(
                f"no stored stratum for n={n}: the store holds {self._held()}"
                + ("; the signs pass every 4- and 5-point relation" if n <= 12 else "")
            )
        atlas = self.atlases[n]
        index = atlas.strat.index_of(encode(s))
        if index < 0:
            raise NotAStratum(f"{signs} is not a stratum of the {atlas.strat.mode} store for n={n}")
        return atlas, index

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

    # ---- classify ------------------------------------------------------------------------
    def _points(self, points, normal=None) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64) if not isinstance(points, np.ndarray) else points
        if p.ndim != 2 or p.shape[1] not in (2, 3):
            raise InvalidInput(f"points must be a list of [x, y] or [x, y, z]; got shape {list(p.shape)}")
        if p.shape[0] > self.limits.max_points:
            raise PayloadTooLarge(
                f"a configuration has at most {self.limits.max_points} points; got {p.shape[0]}"
            )
        if p.shape[0] < 3:
            raise InvalidInput(f"a configuration needs at least 3 points; got {p.shape[0]}")
        q = project(p, normal)
        pairs = coincident_pairs(q)
        if pairs:
            named = [(a + 1, b + 1) for a, b in pairs]
            raise CoincidentPoints(
                "coincident points: "
                + ", ".join(f"p{a} = p{b}" for a, b in named)
                + (" (after projection onto the table plane)" if p.shape[1] == 3 else ""),
                named,
            )
        return q

    def classify(self, points, tolerance: float = 0.0, normal=None) -> dict:
        """The sign vector of a configuration, its stratum and states (see the API docs)."""
        if not (isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0):
            raise InvalidInput("tolerance must be a finite number >= 0")
        q = self._points(points, normal)
        n = q.shape[0]
        s = orientation_signs(q)
        degenerate = (s == 0) | (near_walls(q, tolerance) if tolerance > 0 else False)
        tri = triples(n)
        out: dict[str, Any] = {
            "n": n,
            "signs": to_string(s),
            "degenerate": [[a + 1 for a in tri[t]] for t in np.nonzero(degenerate)[0].tolist()],
            "stored": n in self.atlases,
            "stratum": None,
            "consistent": [],
            "consistent_count": 0,
            "states": {},
            "valid": None,
            "note": None,
        }
        if n not in self.atlases or degenerate.any():
            out["valid"] = find_violation(s) is None if n <= 12 else None
        else:
            out["valid"] = True  # a realised uniform vector: checked below against the store
        if n not in self.atlases:
            if n <= MAX_CODE_N and not degenerate.any():
                out["states"] = {"sn": to_string(sn_label(s))}
            out["note"] = f"no stored stratum exists for n={n}: the store holds {self._held()}"
            return out
        atlas = self.atlases[n]
        if not degenerate.any():
            index = atlas.strat.index_of(encode(s))
            if index < 0:  # a realised uniform vector is always a stratum of a complete store
                raise NotAStratum(f"{out['signs']} is missing from the store for n={n}")
            out["stratum"] = self._stratum_body(atlas, index)
            out["consistent"] = [out["signs"]]
            out["consistent_count"] = 1
            out["states"] = out["stratum"]["states"]
            return out
        found = atlas.consistent(s, degenerate)
        out["consistent_count"] = int(found.size)
        out["consistent"] = [self._signs(c, n) for c in atlas.codes[found[: self.limits.max_consistent]]]
        for kind, labels in atlas.strat.states.items():
            uniq = np.unique(np.asarray(labels)[found])
            if uniq.size == 1:
                out["states"][kind] = self._signs(uniq[0], n)
        out["note"] = (
            f"{len(out['degenerate'])} triple(s) lie on a wall"
            + (f" or within {tolerance} of one" if tolerance > 0 else "")
            + "; "
            f"{found.size} stored strata resolve them"
            + (f" (the first {self.limits.max_consistent} listed)" if found.size > self.limits.max_consistent else "")
            + "; states listed are those all of them share"
        )
        return out

    def classify_many(self, configurations: Sequence, tolerance: float = 0.0, normal=None) -> list[dict]:
        """:meth:`classify` for each configuration; errors name the configuration's index."""
        if len(configurations) > self.limits.max_configurations:
            raise PayloadTooLarge(
                f"a batch has at most {self.limits.max_configurations} configurations; got {len(configurations)}"
            )
        out = []
        for i, pts in enumerate(configurations):
            try:
                out.append(self.classify(pts, tolerance, normal))
            except ClothstrataError as exc:
                exc.args = (f"configurations[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
        return out

    def classify_array(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """Vectorised exact classification of a (B, n, 2) array, for notebooks and benchmarks.

        Returns ``signs`` (B, C(n,3)) int8, ``index`` (B,) stratum indices (-1 where some sign
        is 0) and, per state kind, (B,) label codes (-1 likewise). No coincidence check.
        """
        p = np.asarray(points)
        if p.ndim != 3 or p.shape[-1] != 2:
            raise InvalidInput(f"points must have shape (B, n, 2); got {list(p.shape)}")
        atlas = self.atlas(p.shape[1])
        s = orientation_signs(p)
        wall = (s == 0).any(axis=1)
        index = atlas.indices_of(encode_many(s))
        index[wall] = -1
        out = {"signs": s, "index": index}
        for kind, labels in atlas.strat.states.items():
            out[kind] = np.where(index >= 0, np.asarray(labels)[np.maximum(index, 0)], -1)
        return out

    # ---- transitions ---------------------------------------------------------------------
    def _endpoint(self, spec: Mapping, role: str) -> tuple[Atlas, int]:
        if "signs" in spec and spec["signs"] is not None:
            return self.lookup(spec["signs"])
        if "points" in spec and spec["points"] is not None:
            c = self.classify(spec["points"], 0.0, spec.get("normal"))
            if c["stratum"] is None:
                if c["degenerate"]:
                    walls = ", ".join("".join(map(str, t)) for t in c["degenerate"])
                    raise InvalidInput(f"the {role} configuration lies on a wall (collinear: {walls})")
                raise NotStored(f"the {role} configuration has n={c['n']}: {c['note']}")
            return self.lookup(c["signs"])
        raise InvalidInput(f"the {role} needs 'signs' or 'points'")

    def shortest(
        self,
        source: Mapping,
        target: Mapping,
        over: str = "strata",
        movable: Sequence[int] | None = None,
        avoid: Sequence[str] | None = None,
        avoid_states: Sequence[Mapping] | None = None,
    ) -> dict:
        """A shortest sequence of wall crossings (see the API docs for the shapes)."""
        atlas, src = self._endpoint(source, "source")
        n = atlas.n
        mov = None
        if movable is not None:
            bad = [p for p in movable if not 1 <= p <= n]
            if bad or not movable:
                raise InvalidInput(f"movable points are labels 1..{n}; got {list(movable)}")
            mov = sorted({p - 1 for p in movable})
        if over != "strata" and over not in atlas.strat.states:
            raise InvalidInput(f"'over' is 'strata' or a state kind of n={n}: {', '.join(atlas.strat.states)}")
        kind = over if over != "strata" else None
        tgt_state = None
        if "state" in target and target["state"] is not None:
            tkind = target.get("kind") or kind or "sn"
            if kind is not None and tkind != kind:
                raise InvalidInput(f"the target state is of kind {tkind!r} but the search is over {kind!r}")
            if tkind not in atlas.strat.states:
                raise InvalidInput(f"unknown state kind {tkind!r} for n={n}; kinds: {', '.join(atlas.strat.states)}")
            tgt_state = (tkind, self._code_for(target["state"], n, "the target state"))
            targets = atlas.members(tkind, tgt_state[1])
        else:
            tatlas, tgt = self._endpoint(target, "target")
            if tatlas.n != n:
                raise InvalidInput(f"source and target have different n ({n} and {tatlas.n})")
            targets = np.asarray([tgt])
        avoid_idx = self._avoided(atlas, kind, avoid or [], avoid_states or [])
        opts = dict(movable=mov, avoid=avoid_idx)
        if kind is None:
            path = atlas.shortest_path(src, targets, **opts)
            body = self._strata_path(atlas, path, mov)
        else:
            of = atlas.state_of(kind)
            t = of[targets[0]] if tgt_state is None else atlas.state_index(kind, tgt_state[1])
            path = atlas.shortest_state_path(kind, int(of[src]), int(t), **opts)
            body = self._state_path(atlas, kind, path, mov)
        return {
            "n": n,
            "over": over,
            "source": body["path"][0]["signs"],
            "target": body["path"][-1]["signs"],
            "target_state": {"kind": tgt_state[0], "label": self._signs(tgt_state[1], n)} if tgt_state else None,
            "length": path.length,
            **body,
        }

    def _avoided(self, atlas: Atlas, kind: str | None, avoid: Sequence[str], states: Sequence[Mapping]) -> list[int]:
        """Node indices (strata, or states of ``kind``) that a path may not visit."""
        n = atlas.n
        out: set[int] = set()
        for i, a in enumerate(avoid):
            code = self._code_for(a, n, f"avoid[{i}]")
            try:
                out.add(atlas.index_of(code) if kind is None else atlas.state_index(kind, code))
            except NotAStratum as exc:
                raise InvalidInput(f"avoid[{i}]: {exc}") from None
        for i, ref in enumerate(states):
            skind = ref.get("kind") or kind or "sn"
            if kind is not None and skind != kind:
                raise InvalidInput(f"avoid_states[{i}] is of kind {skind!r} but the search is over {kind!r}")
            if skind not in atlas.strat.states:
                raise InvalidInput(f"avoid_states[{i}]: unknown state kind {skind!r} for n={n}")
            code = self._code_for(ref["label"], n, f"avoid_states[{i}]")
            try:
                if kind is None:
                    out.update(atlas.members(skind, code).tolist())
                else:
                    out.add(atlas.state_index(kind, code))
            except NotAStratum as exc:
                raise InvalidInput(f"avoid_states[{i}]: {exc}") from None
        return sorted(out)

    @staticmethod
    def _code_for(signs: str, n: int, where: str) -> int:
        s = from_string(signs)
        if s.size != len(triples(n)):
            raise InvalidInput(f"{where}: {signs!r} has {s.size} signs; the source has n={n} ({len(triples(n))} signs)")
        return encode(s)

    def _crossing(self, atlas: Atlas, edge: int, mov) -> dict:
        triple = atlas.edge_triple(edge)
        return {
            "triple": [p + 1 for p in triple],
            "alignment": atlas.edge_alignment(edge),
            "movers": [p + 1 for p in triple if mov is None or p in mov],
            "witness": np.asarray(atlas.strat.edge_witness[edge]).tolist(),
        }

    def _strata_path(self, atlas: Atlas, path: Path, mov) -> dict:
        steps = []
        for (prev, _), (node, edge) in zip([(-1, -1)] + path.steps[:-1], path.steps):
            crossed = None
            if edge >= 0:
                crossed = self._crossing(atlas, edge, mov)
                crossed["from"] = self._signs(atlas.codes[prev], atlas.n)
                crossed["to"] = self._signs(atlas.codes[node], atlas.n)
            steps.append({"signs": self._signs(atlas.codes[node], atlas.n), "crossed": crossed})
        return {"path": steps}

    def _state_path(self, atlas: Atlas, kind: str, path: Path, mov) -> dict:
        labels, of = atlas.state_labels(kind), atlas.state_of(kind)
        steps = []
        prev = None
        for node, edge in path.steps:
            crossed = None
            if edge >= 0:
                a, b = int(atlas.strat.edge_a[edge]), int(atlas.strat.edge_b[edge])
                if of[a] != prev:
                    a, b = b, a
                crossed = self._crossing(atlas, edge, mov)
                crossed["from"] = self._signs(atlas.codes[a], atlas.n)
                crossed["to"] = self._signs(atlas.codes[b], atlas.n)
            steps.append({"signs": self._signs(labels[node], atlas.n), "crossed": crossed})
            prev = node
        return {"path": steps}

    # ---- states --------------------------------------------------------------------------
    def _kind(self, n: int, kind: str) -> Atlas:
        atlas = self.atlas(n)
        if kind not in atlas.strat.states:
            raise InvalidInput(f"unknown state kind {kind!r} for n={n}; kinds: {', '.join(atlas.strat.states)}")
        return atlas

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

    # ---- meshes --------------------------------------------------------------------------
    def _mesh(self, vertices, corners, kind: str, m: int, normal):
        if m != MESH_M:
            raise InvalidInput(f"only m = {MESH_M} (the 4 corners and one vertex) is implemented; got m={m}")
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] not in (2, 3):
            raise InvalidInput(f"vertices must be a list of [x, y] or [x, y, z]; got shape {list(v.shape)}")
        if v.shape[0] > self.limits.max_vertices:
            raise PayloadTooLarge(f"a mesh has at most {self.limits.max_vertices} vertices; got {v.shape[0]}")
        if v.shape[0] < 5:
            raise InvalidInput(f"a mesh needs the 4 corners and at least one more vertex; got {v.shape[0]}")
        atlas = self._kind(MESH_M, kind)
        pairs = coincident_pairs(project(v, normal)[np.asarray(corners, dtype=np.int64)]) if _corners_ok(corners, v.shape[0]) else []
        if pairs:
            named = [(int(corners[a]), int(corners[b])) for a, b in pairs]
            raise CoincidentPoints(
                "coincident corners: " + ", ".join(f"vertices {a} and {b}" for a, b in named), named
            )
        return distribution(v, np.asarray(corners), atlas.strat, kind, normal)

    def mesh_distribution(self, vertices, corners, kind: str = "sn", m: int = MESH_M, normal=None) -> dict:
        """Zones and the state histogram of a mesh's vertices (corners p1..p4, vertex p5)."""
        d = self._mesh(vertices, corners, kind, m, normal)
        names = [self._signs(c, MESH_M) for c in d.labels.tolist()]
        return {
            "kind": kind,
            "m": m,
            "n_vertices": int(d.zones.size),
            "binned": d.binned,
            "labels": names,
            "counts": d.counts.tolist(),
            "histogram": d.histogram.tolist(),
            "zones": [None if z < 0 else names[z] for z in d.zones.tolist()],
            "on_wall": d.on_wall.tolist(),
        }

    def mesh_distance(self, meshes: Sequence[Mapping], kind: str = "sn", m: int = MESH_M, normal=None) -> dict:
        """Euclidean distances between the normalised histograms of several meshes (Fig 13)."""
        if not meshes:
            raise InvalidInput("give at least one mesh")
        if len(meshes) > self.limits.max_meshes:
            raise PayloadTooLarge(f"at most {self.limits.max_meshes} meshes per request; got {len(meshes)}")
        total = sum(len(mesh["vertices"]) for mesh in meshes)
        if total > self.limits.max_vertices:
            raise PayloadTooLarge(f"at most {self.limits.max_vertices} vertices in all; got {total}")
        dists = []
        for i, mesh in enumerate(meshes):
            try:
                dists.append(self._mesh(mesh["vertices"], mesh["corners"], kind, m, normal))
            except ClothstrataError as exc:
                exc.args = (f"meshes[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
        hist = np.stack([d.histogram for d in dists])
        return {
            "kind": kind,
            "m": m,
            "labels": [self._signs(c, MESH_M) for c in dists[0].labels.tolist()],
            "histograms": hist.tolist(),
            "binned": [d.binned for d in dists],
            "on_wall": [int(d.on_wall.size) for d in dists],
            "distances": distance_matrix(hist).tolist(),
        }

    # ---- meta ----------------------------------------------------------------------------
    def meta(self) -> dict:
        """Version, the store's build_info, the reproduced tables and the request limits."""
        from .core.stratify import PAPER_TABLE1, PAPER_TABLE2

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
