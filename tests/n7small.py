"""A CI-sized n = 7 stratification: a few S_7 orbits and every adjacency among them.

The full n = 7 build takes minutes (``benchmarks/bench_n7.py``); this builds the same kind of
:class:`~service.core.strata.model.Stratification` for the first ``k`` orbits reached from sigma* by
one-sign flips, the way ``build_stratification`` builds the whole: stratum witnesses per orbit
(grown from n = 6), walls witnessed or refuted per orbit representative, transported to every
member by the group element (compact: :class:`~service.core.strata.model.Transported`), then the
states of every kind computed on these strata. The store re-checks every witness exactly when
it is written, so a wrong one fails the fixture.
"""

from __future__ import annotations

import numpy as np

from service.core.build import stratify
from service.core.build.stratify import certified_edges
from service.core.graph.distances import distance_table
from service.core.strata.enumerate import flip_candidates
from service.core.strata.model import Stratification, Transported
from service.core.geometry.signs import triples
from service.core.strata.states import compute_states
from service.core.strata.witness import WitnessPool

N = 7


def orbits_from_sigma(codes, rep, k: int) -> list[int]:
    """The representatives (indices) of the first k S_7 orbits reached from sigma* (breadth-first
    over one-sign flips of the representatives)."""
    T = len(triples(N))
    chosen, i = [int(rep[np.searchsorted(codes, 0)])], 0
    while i < len(chosen) and len(chosen) < k:
        r = chosen[i]
        for pos in range(T):
            flipped = int(codes[r]) ^ (1 << (T - 1 - pos))
            j = int(np.searchsorted(codes, flipped))
            if j < len(codes) and int(codes[j]) == flipped and int(rep[j]) not in chosen:
                chosen.append(int(rep[j]))
                if len(chosen) == k:
                    break
        i += 1
    return sorted(chosen)


def few_orbits(codes, rep, perm, pool: WitnessPool, k: int = 4) -> Stratification:
    """The compact Stratification of the first k orbits from sigma* (see the module doc)."""
    reps = orbits_from_sigma(codes, rep, k)
    idx = np.flatnonzero(np.isin(rep, reps))
    sub, srep, sperm = codes[idx], rep[idx], perm[idx]
    R = np.asarray(reps, dtype=np.int64)
    one = WitnessPool(N, R, {r: pool.pool[r] for r in reps})
    witnesses = Transported(np.stack([pool.pool[r][0] for r in reps]), np.searchsorted(R, srep), sperm.astype(np.int8))
    walls, refuted = stratify._rep_walls(codes, N, rep, perm, one, None)
    A, B, P = flip_candidates(sub, N)  # pairs inside the few orbits only
    A, B, P, middle, edge_witness, gone = certified_edges(sub, N, A, B, P, srep, sperm, walls, refuted)
    states = compute_states(sub, N, (codes[srep],))
    s = Stratification(N, "exact", sub, witnesses, A, B, P, middle, edge_witness, states, {})
    s.extra.update(orbits=len(reps), refuted_flips=gone, wall_orbit_witnesses=len(edge_witness.base),
                   few_orbits=True)
    s.distances = distance_table(s)
    return s
