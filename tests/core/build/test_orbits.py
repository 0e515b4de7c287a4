"""The stratification held by its orbits: the flat build's counts, and a re-verification that
refuses every kind of tampering."""

import dataclasses

import numpy as np
import pytest

from service.core.errors import WitnessError
from service.core.build.orbits import OrbitStratification, build_orbit_stratification, verify_orbit_stratification
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def six():
    return build_orbit_stratification(6)


def test_the_orbits_give_the_flat_builds_counts(six):
    flat = build_stratification(6)
    assert (six.n_strata, six.n_adjacencies, six.degree_set()) == (flat.n_strata, flat.n_edges, flat.degree_set())
    deg = np.bincount(np.concatenate([flat.edge_a, flat.edge_b]), minlength=flat.n_strata)
    assert six.degree_counts() == dict(zip(*np.unique(deg, return_counts=True)))


def test_five_is_whole_too():
    s = build_orbit_stratification(5)
    assert (s.n_orbits, s.n_strata, s.n_adjacencies) == (3, 264, 600)


def test_arrays_round_trip(six):
    again = OrbitStratification.from_arrays(6, dict(six.arrays()), six.count_by_extension)
    verify_orbit_stratification(again)
    assert again.n_adjacencies == six.n_adjacencies


def _with(s, **changes):
    return dataclasses.replace(s, **{k: v.copy() if isinstance(v, np.ndarray) else v for k, v in changes.items()})


@pytest.mark.parametrize("what", ["wall", "middle", "perm", "stabiliser", "witness", "dropped", "count"])
def test_tampering_is_refused(six, what):
    s = _with(six, flip_wall=six.flip_wall, flip_middle=six.flip_middle, flip_perm=six.flip_perm,
              stabiliser=six.stabiliser, witness=six.witness)
    if what == "wall":
        s.flip_wall[3, 0] += 1
    elif what == "middle":
        s.flip_middle[0] = [x for x in range(6) if x != s.flip_middle[0]][0]
    elif what == "perm":
        s.flip_perm[5] = s.flip_perm[5][[1, 0, 2, 3, 4, 5]]
    elif what == "stabiliser":
        s.stabiliser[0] += 1
    elif what == "witness":
        s.witness[2] = s.witness[2][[1, 0, 2, 3, 4, 5]]
    elif what == "dropped":
        keep = np.arange(len(s.flip_orbit)) != 7
        s = dataclasses.replace(s, flip_orbit=s.flip_orbit[keep], flip_pos=s.flip_pos[keep],
                                flip_target=s.flip_target[keep], flip_perm=s.flip_perm[keep],
                                flip_wall=s.flip_wall[keep], flip_middle=s.flip_middle[keep])
    else:
        s = dataclasses.replace(s, count_by_extension=s.count_by_extension + 720)
    with pytest.raises(WitnessError):
        verify_orbit_stratification(s)
