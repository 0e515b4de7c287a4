import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st_

from service.core.strata.enumerate import enumerate_strata
from service.core.errors import InvalidInput, WitnessError
from service.core.strata.model import state_kinds
from service.core.geometry.orientation import integer_signs, orientation_signs
from service.core.geometry.signs import decode_many, encode_many, from_string, to_string, triples
from service.core.strata.states import state_graph
from service.core.build.stratify import PAPER_TABLE1, PAPER_TABLE2, build_stratification, verify_stratification


@pytest.fixture(scope="module")
def built():
    return {(n, m): build_stratification(n, m) for n in (3, 4, 5, 6) for m in ("exact", "paper")}


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_paper_mode_reproduces_table_1(built, n):
    s = built[(n, "paper")]
    assert (s.n_strata, s.n_edges, s.degree_set()) == PAPER_TABLE1[n]


@pytest.mark.parametrize("n", [3, 4, 5, 6])
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_table_2_in_both_modes(built, n, mode):
    st = built[(n, mode)].states
    assert (len(set(st["sn"].tolist())), len(set(st["sigma"].tolist()))) == PAPER_TABLE2[n]


def test_exact_mode_counts(built):
    got = {n: (built[(n, "exact")].n_strata, built[(n, "exact")].n_edges, built[(n, "exact")].degree_set()) for n in (3, 4, 5, 6)}
    assert got == {
        3: (2, 1, [1]),
        4: (14, 24, [3, 4]),
        5: (264, 600, [4, 5]),
        6: (11904, 36000, [5, 6, 7, 9, 10]),
    }
    # every pair of strata one sign apart is certified adjacent at n = 6; the paper misses 5760
    assert len(built[(6, "exact")].extra["paper_missed"]) == 5760
    assert built[(6, "exact")].extra["paper_adjacencies"] == 30240


def test_paper_missed_have_real_witnesses(built):
    for m in built[(6, "exact")].extra["paper_missed"][:300]:
        w = np.asarray(m["witness"])
        s = orientation_signs(w)
        zero = triples(6).index(tuple(x - 1 for x in m["triple"]))
        expect_a = from_string(m["a"])
        expect_b = from_string(m["b"])
        assert s[zero] == 0 and (s != 0).sum() == 19
        assert (np.delete(s, zero) == np.delete(expect_a, zero)).all()
        assert (np.delete(s, zero) == np.delete(expect_b, zero)).all()
        assert expect_a[zero] == -expect_b[zero]


@pytest.mark.parametrize("n", [4, 5, 6])
def test_witnesses_recheck_independently(built, n):
    s = built[(n, "exact")]
    assert (integer_signs(s.witnesses) == decode_many(s.codes, n)).all()
    walls = integer_signs(s.edge_witness)
    assert ((walls == 0).sum(axis=1) == 1).all()
    assert (np.argmax(walls == 0, axis=1) == s.edge_triple).all()
    assert np.abs(s.witnesses).max() < 2**31 and np.abs(s.edge_witness).max() < 2**31


def test_random_point_sets_classify_into_strata(built):
    rng = np.random.default_rng(11)
    for n in (3, 4, 5, 6):
        codes = built[(n, "exact")].codes
        s = orientation_signs(rng.normal(size=(5000, n, 2)))
        assert np.isin(encode_many(s), codes).all()


def test_verify_catches_tampering(built):
    s = build_stratification(5)
    s.witnesses[3] *= np.asarray([-1, 1])  # the mirror: every sign flips
    with pytest.raises(WitnessError, match="stratum witnesses"):
        verify_stratification(s)
    s = build_stratification(5)
    s.edge_witness[7] *= np.asarray([-1, 1])
    with pytest.raises(WitnessError, match="wall witness"):
        verify_stratification(s)
    s = build_stratification(5)
    s.edge_middle[0] = (s.edge_middle[0] + 1) % 5
    with pytest.raises(WitnessError, match="middle"):
        verify_stratification(s)


def test_state_refinements_and_self_loops(built):
    s = built[(6, "exact")]
    st = s.states
    assert list(st) == state_kinds(6)

    def refines(fine, coarse):
        pairs = set(zip(st[fine].tolist(), st[coarse].tolist()))
        return len(pairs) == len(set(st[fine].tolist()))

    assert refines("sigma", "sn") and refines("cyclic", "sn")
    assert refines("gamma_mn_5", "sn") and refines("gamma_nm_5", "sigma")
    # every label is the lowest member of its state
    for kind, lab in st.items():
        low = {}
        for c, l in zip(s.codes.tolist(), lab.tolist()):
            low[l] = min(low.get(l, c), c)
        assert all(k == v for k, v in low.items()), kind
    # sigma*-states never hold two adjacent strata; S_n-states do (section 4)
    loops = lambda kind: [e for e in state_graph(st[kind], s.edge_a, s.edge_b)[2] if e[0] == e[1]]  # noqa: E731
    assert all(loops(kind) == [] for kind in st)  # at n = 6 no state holds a wall at all
    s5 = built[(5, "exact")]
    loops5 = {k: sum(1 for e in state_graph(v, s5.edge_a, s5.edge_b)[2] if e[0] == e[1]) for k, v in s5.states.items()}
    assert loops5 == {"sn": 2, "sigma": 0, "cyclic": 0, "gamma_mn_4": 7, "gamma_nm_4": 0}
    assert {k: len(set(v.tolist())) for k, v in st.items()} == {
        "sn": 20, "sigma": 150, "cyclic": 2000, "gamma_mn_4": 98, "gamma_nm_4": 287, "gamma_mn_5": 314, "gamma_nm_5": 302,
    }


def test_s5_state_labels_are_the_papers():
    st = build_stratification(5).states["sn"]
    labels = sorted({to_string(x) for x in decode_many(np.unique(st), 5)})
    assert labels == ["++++++++++", "+++++++++-", "+++++++---"]  # C, A, B of Figure 12


@pytest.mark.parametrize("n,mode", [(2, "exact"), (8, "exact"), (7, "paper"), (5, "fast")])
def test_bad_parameters(n, mode):
    with pytest.raises(InvalidInput):
        build_stratification(n, mode)


_STRATA = {n: set(enumerate_strata(n).tolist()) for n in (3, 4, 5, 6)}


@st_.composite
def general_position(draw):
    n = draw(st_.integers(min_value=3, max_value=6))
    pts = draw(st_.lists(st_.tuples(st_.floats(-100, 100), st_.floats(-100, 100)), min_size=n, max_size=n))
    return np.asarray(pts)


@settings(max_examples=400, deadline=None)
@given(general_position())
def test_hypothesis_point_sets_classify_into_strata(pts):
    s = orientation_signs(pts)
    assume((s != 0).all())
    assert encode_many(s[None])[0] in _STRATA[len(pts)]
