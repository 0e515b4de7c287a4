"""The store's rows, computed from Stratifications: the content tables in canonical order, the
content sha256 over them, row counts and the paper's tables. Shared by the build (which
writes these rows) and the reader (which recomputes the hash from the database).

The canonical order is primary-key order (``models.CONTENT_TABLES``); every row is hashed
as its values in column order, ``str()``-ed and tab-joined, one line each, with a ``#table``
line before each table.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator
from itertools import islice, repeat

import numpy as np

from service.core.strata.model import Stratification, Transported, state_kinds
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode_many, encode_many, minus_count, triples
from service.core.strata.witness import middle_point

from . import models as m

__all__ = [
    "canonical",
    "kinds_of",
    "content_rows",
    "ContentHasher",
    "counts_of",
    "tables_from_counts",
    "jsonable",
    "json_default",
    "json_points",
    "json_points_many",
    "sign_strings",
    "is_compact",
    "compact_arrays",
    "ARRAY_DTYPES",
    "state_adjacency_array",
    "orbit_counts_of",
    "ORBIT_PREFIX",
]

#: the ``arrays`` rows of an n stored by its orbits are named ``orbit:<name>``
ORBIT_PREFIX = "orbit:"

#: the arrays of a compact stratification, in canonical order, with their stored dtypes; then
#: one ``state:<kind>`` array (int64 label codes) per state kind, then one
#: ``state_adjacencies:<kind>`` array ((K, 3) int64: label_a <= label_b, count) per kind
ARRAY_DTYPES = {
    "codes": "<i8",
    "witness_orbit": "<i4",
    "witness_perm": "i1",
    "edge_a": "<i4",
    "edge_b": "<i4",
    "edge_triple": "i1",
    "edge_middle": "i1",
    "edge_wall": "<i4",
}

_CHUNK = 10_000


def canonical(s: Stratification) -> Stratification:
    """The same Stratification with its edges in the store's order: by (edge_a, edge_b).

    This is the order :meth:`StoreReader.load` returns; codes are already ascending.
    """
    order = np.lexsort((s.edge_b, s.edge_a))
    if np.array_equal(order, np.arange(order.shape[0])):
        return s
    return Stratification(
        n=s.n,
        mode=s.mode,
        codes=s.codes,
        witnesses=s.witnesses,
        edge_a=s.edge_a[order],
        edge_b=s.edge_b[order],
        edge_triple=s.edge_triple[order],
        edge_middle=s.edge_middle[order],
        edge_witness=s.edge_witness[order],
        states=s.states,
        timings=s.timings,
        extra=s.extra,
        distances=s.distances,
    )


def is_compact(s: Stratification) -> bool:
    """Whether s is stored compactly: when its witnesses are held per orbit (by default from
    n = 7 on, ``service.core.build.stratify.COMPACT_N``; see ``service.store.models``)."""
    return isinstance(s.witnesses, Transported)


def compact_arrays(s: Stratification) -> list[tuple[str, np.ndarray]]:
    """(name, array in its stored dtype) of a compact stratification, in canonical order.

    The witnesses must be :class:`Transported` and each edge's group element that of its
    first stratum (how ``build_stratification`` makes them); StoreError-free: ValueError else.
    """
    w, ew = s.witnesses, s.edge_witness
    if not isinstance(w, Transported) or not isinstance(ew, Transported):
        raise ValueError(f"n={s.n}: a compact store needs witnesses held per orbit")
    if not np.array_equal(np.asarray(ew.perm), np.asarray(w.perm)[s.edge_a]):
        raise ValueError(f"n={s.n}: an edge's group element is not its first stratum's")
    cols = {
        "codes": s.codes,
        "witness_orbit": w.ref,
        "witness_perm": w.perm,
        "edge_a": s.edge_a,
        "edge_b": s.edge_b,
        "edge_triple": s.edge_triple,
        "edge_middle": s.edge_middle,
        "edge_wall": ew.ref,
    }
    out = []
    for name, dt in ARRAY_DTYPES.items():
        a = np.asarray(cols[name])
        b = np.ascontiguousarray(a.astype(dt))
        if not np.array_equal(a, b):
            raise ValueError(f"n={s.n}: {name} does not fit {dt}")
        out.append((name, b))
    for kind in kinds_of(s):
        out.append((f"state:{kind}", np.ascontiguousarray(np.asarray(s.states[kind]).astype("<i8"))))
    for kind in kinds_of(s):
        out.append((f"state_adjacencies:{kind}", state_adjacency_array(s, kind)))
    if s.distances is not None:
        out.append(("orbit_distances", np.ascontiguousarray(s.distances, dtype=np.uint8)))
    return out


def state_adjacency_array(s: Stratification, kind: str) -> np.ndarray:
    """(K, 3) int64 (label_a, label_b, count), label_a <= label_b ascending: the state
    adjacencies of one kind as label codes (a compact store keeps them as this array)."""
    lab = np.asarray(s.states[kind], dtype=np.int64)
    if s.n_edges == 0:
        return np.zeros((0, 3), dtype="<i8")
    labels, num = np.unique(lab, return_inverse=True)
    num = num.reshape(-1)
    ia, ib = num[s.edge_a], num[s.edge_b]
    x, y, c = _pair_counts(np.minimum(ia, ib), np.maximum(ia, ib))
    return np.ascontiguousarray(np.stack([labels[x], labels[y], c], axis=1).astype("<i8"))


def json_points(w: np.ndarray) -> str:
    """One configuration (n, 2) as compact JSON ``[[x,y],...]``."""
    return json_points_many(np.asarray(w)[None])[0]


def json_points_many(w: np.ndarray) -> list[str]:
    """(S, n, 2) integer configurations as compact JSON strings, one per configuration."""
    w = np.asarray(w)
    if w.shape[0] == 0:
        return []
    n = w.shape[1]
    fmt = "[" + ",".join(["[%d,%d]"] * n) + "]"
    return [fmt % tuple(r) for r in w.reshape(w.shape[0], 2 * n).tolist()]


def sign_strings(codes: np.ndarray, n: int) -> list[str]:
    if codes.shape[0] == 0:
        return []
    d = decode_many(codes, n)
    chars = np.where(d > 0, ord("+"), ord("-")).astype(np.uint8)
    raw = chars.tobytes().decode("ascii")
    w = d.shape[1]
    return [raw[i * w : (i + 1) * w] for i in range(d.shape[0])]


def _state_ids(strats: dict[int, Stratification]) -> dict[tuple[int, str], tuple[np.ndarray, np.ndarray]]:
    """(n, kind) -> (sorted unique labels, their state ids); ids are 1.. in (n, kind, label) order."""
    out = {}
    next_id = 1
    for n in sorted(strats):
        s = strats[n]
        for kind in kinds_of(s):
            labels = np.unique(np.asarray(s.states[kind], dtype=np.int64))
            ids = np.arange(next_id, next_id + labels.shape[0], dtype=np.int64)
            next_id += labels.shape[0]
            out[(n, kind)] = (labels, ids)
    return out


def kinds_of(s: Stratification) -> list[str]:
    """The state kinds of s: those of state_kinds(n) first, then any others by name."""
    known = [k for k in state_kinds(s.n) if k in s.states]
    return known + sorted(k for k in s.states if k not in known)


def _pair_counts(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct (lo, hi) pairs of non-negative ints in lexicographic order, with multiplicity."""
    base = np.int64(max(int(hi.max()), int(lo.max())) + 1)
    keys, counts = np.unique(lo.astype(np.int64) * base + hi.astype(np.int64), return_counts=True)
    return keys // base, keys % base, counts


def content_rows(strats: dict[int, Stratification], orbit_strats: dict | None = None) -> Iterator[tuple[str, list[tuple]]]:
    """(table name, chunk of row tuples in ``CONTENT_TABLES`` column order) for every content
    table, in canonical (primary key) order: the order the content sha256 is computed in.

    ``orbit_strats`` ({n: :class:`~service.core.build.orbits.OrbitStratification`}, n above
    every n of ``strats``) are stored as ``arrays`` rows named ``orbit:<name>`` only."""
    strats = {n: canonical(strats[n]) for n in sorted(strats)}
    orbit_strats = dict(sorted((orbit_strats or {}).items()))
    ids = _state_ids(strats)

    def strata_rows():
        for n, s in strats.items():
            if is_compact(s):
                continue
            yield from zip(
                repeat(n),
                s.codes.tolist(),
                sign_strings(s.codes, n),
                minus_count(s.codes).tolist(),
                s.degrees().tolist(),
                json_points_many(s.witnesses),
            )

    def adjacency_rows():
        for n, s in strats.items():
            if is_compact(s):
                continue
            names = [f"{i + 1},{j + 1},{k + 1}" for i, j, k in triples(n)]
            yield from zip(
                repeat(n),
                s.codes[s.edge_a].tolist(),
                s.codes[s.edge_b].tolist(),
                s.edge_triple.tolist(),
                [names[p] for p in s.edge_triple.tolist()],
                (s.edge_middle + 1).tolist(),
                json_points_many(s.edge_witness),
            )

    def state_rows():
        for (n, kind), (labels, sid) in ids.items():
            lab = np.asarray(strats[n].states[kind], dtype=np.int64)
            sizes = np.bincount(np.searchsorted(labels, lab), minlength=labels.shape[0])
            yield from zip(
                sid.tolist(),
                repeat(n),
                repeat(kind),
                labels.tolist(),
                sign_strings(labels, n),
                sizes.tolist(),
            )

    def member_rows():
        for (n, kind), (labels, sid) in ids.items():
            s = strats[n]
            if is_compact(s):
                continue
            member_id = sid[np.searchsorted(labels, np.asarray(s.states[kind], dtype=np.int64))]
            order = np.lexsort((s.codes, member_id))
            yield from zip(member_id[order].tolist(), repeat(n), s.codes[order].tolist())

    def state_adjacency_rows():
        for (n, kind), (labels, sid) in ids.items():
            s = strats[n]
            if s.n_edges == 0 or is_compact(s):
                continue
            lab = np.asarray(s.states[kind], dtype=np.int64)
            ia = sid[np.searchsorted(labels, lab[s.edge_a])]
            ib = sid[np.searchsorted(labels, lab[s.edge_b])]
            x, y, c = _pair_counts(np.minimum(ia, ib), np.maximum(ia, ib))
            yield from zip(x.tolist(), y.tolist(), c.tolist())

    def orbit_rows():
        for n, s in strats.items():
            if is_compact(s):
                base = s.witnesses.base
                rep = encode_many(integer_signs(base))
                yield from zip(repeat(n), range(len(base)), rep.tolist(), json_points_many(base))

    def wall_rows():
        for n, s in strats.items():
            if is_compact(s):
                base = s.edge_witness.base
                zero = np.argmax(integer_signs(base) == 0, axis=1).tolist() if len(base) else []
                T = triples(n)
                mid = [middle_point(w, T[p]) + 1 for w, p in zip(base, zero)]
                yield from zip(repeat(n), range(len(base)), zero, mid, json_points_many(base))

    def array_rows():
        for n, s in strats.items():
            if is_compact(s):
                for i, (name, a) in enumerate(compact_arrays(s)):
                    yield n, i, name, a.dtype.str, ",".join(map(str, a.shape)), a.tobytes()
        for n, o in orbit_strats.items():
            for i, (name, a) in enumerate(o.arrays()):
                yield n, i, f"{ORBIT_PREFIX}{name}", a.dtype.str, ",".join(map(str, a.shape)), a.tobytes()

    gens = {
        "orbit_witnesses": orbit_rows,
        "wall_witnesses": wall_rows,
        "arrays": array_rows,
        "strata": strata_rows,
        "adjacencies": adjacency_rows,
        "states": state_rows,
        "state_members": member_rows,
        "state_adjacencies": state_adjacency_rows,
    }
    for table, _cols, _order in m.CONTENT_TABLES:
        rows = gens[table]()
        while chunk := list(islice(rows, _CHUNK)):
            yield table, chunk


class ContentHasher:
    """sha256 over the content tables' rows in canonical order; the build and the reader feed
    it the same rows (tuples in ``CONTENT_TABLES`` column order), table by table."""

    def __init__(self):
        self._h = hashlib.sha256()
        self._table = None
        # every value str()-ed, tab-separated: "%s" is str() for ints and strings alike
        self._formats = {t: "\t".join(["%s"] * len(cols)) for t, cols, _ in m.CONTENT_TABLES}

    def add_rows(self, table: str, rows: Iterable[tuple]) -> None:
        """Hash rows (tuples, not Row objects) of one table; tables in CONTENT_TABLES order."""
        if table != self._table:
            self._h.update(f"#{table}\n".encode())
            self._table = table
        fmt = self._formats[table]
        rows = iter(rows)
        if table == "arrays":  # the data by its own sha256, not its bytes' str()
            rows = (r[:-1] + (hashlib.sha256(bytes(r[-1])).hexdigest(),) for r in rows)
        while chunk := list(islice(rows, _CHUNK)):
            self._h.update(("\n".join(map(fmt.__mod__, chunk)) + "\n").encode())

    def hexdigest(self) -> str:
        return self._h.hexdigest()


def counts_of(strats: dict[int, Stratification]) -> dict[str, dict]:
    out = {}
    for n, s in sorted(strats.items()):
        kinds = kinds_of(s)
        n_state_adj = 0
        per_kind = {}
        for kind in kinds:
            # state numbers, not label codes: codes of n = 7 overflow the pair key
            labels, lab = np.unique(np.asarray(s.states[kind], dtype=np.int64), return_inverse=True)
            per_kind[kind] = int(labels.shape[0])
            lab = lab.reshape(-1)
            if s.n_edges:
                pa, pb = lab[s.edge_a], lab[s.edge_b]
                n_state_adj += _pair_counts(np.minimum(pa, pb), np.maximum(pa, pb))[2].shape[0]
        n_states = sum(per_kind.values())
        compact = is_compact(s)
        rows = {
            "strata": 0 if compact else s.n_strata,
            "adjacencies": 0 if compact else s.n_edges,
            "states": n_states,
            "state_members": 0 if compact else s.n_strata * len(kinds),
            "state_adjacencies": 0 if compact else int(n_state_adj),
            "orbit_witnesses": len(s.witnesses.base) if compact else 0,
            "wall_witnesses": len(s.edge_witness.base) if compact else 0,
            "arrays": len(ARRAY_DTYPES) + 2 * len(kinds) + (s.distances is not None) if compact else 0,
        }
        out[str(n)] = {
            "layout": "compact" if compact else "rows",
            "rows": rows,
            "strata": s.n_strata,
            "adjacencies": s.n_edges,
            "degree_set": s.degree_set(),
            "states": per_kind,
            "state_members": s.n_strata * len(kinds),
            "state_adjacencies": int(n_state_adj),
        }
    return out


def orbit_counts_of(orbit_strats: dict) -> dict[str, dict]:
    """build_info's ``orbit_counts``: per n stored by its orbits, the counts printed by
    ``clothstrata tables`` and the rows written."""
    out = {}
    for n, o in sorted(orbit_strats.items()):
        out[str(n)] = {
            "layout": "orbits",
            "rows": {"arrays": len(o.arrays())},
            "orbits": o.n_orbits,
            "strata": o.n_strata,
            "strata_by_extension": int(o.count_by_extension),
            "adjacencies": o.n_adjacencies,
            "degree_set": o.degree_set(),
            "degree_counts": {str(d): c for d, c in o.degree_counts().items()},
            "flips": int(len(o.flip_orbit)),
            "refuted_flips": int(o.refuted),
            "states": {"sn": o.n_orbits},
        }
    return out


def tables_from_counts(counts: dict[str, dict]) -> tuple[dict, dict]:
    """(table1, table2) in the paper's terms, from build_info counts."""
    t1 = {
        n: {"strata": c["strata"], "adjacencies": c["adjacencies"], "degree_set": c["degree_set"]}
        for n, c in counts.items()
    }
    t2 = {n: {"sn": c["states"].get("sn"), "sigma": c["states"].get("sigma")} for n, c in counts.items()}
    return t1, t2



def json_default(x):
    """``default=`` for json.dumps: numpy scalars and arrays as Python values."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def jsonable(x):
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


