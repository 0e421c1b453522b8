"""The Table I fuzzy controller for η and α (fuzzy_avoid.core.adaptation)."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_avoid.core.adaptation import LABELS5, TABLE_I, AdaptationController, five_sets

E = 0.005  # the tests of Table I's reading hold at any e; the paper's printed one


def _reference(ce: float, cce: float, e: float, u_eta: float, u_alpha: float) -> list[float]:
    """A naive Mamdani controller: all 25 rules, all five output sets, fine grid."""
    out = []
    for o, u in ((0, u_eta), (1, u_alpha)):
        grid = np.linspace(-u, u, 8001)
        peaks = np.array([-u, -u / 2, 0, u / 2, u])
        sets = np.clip(1 - np.abs(grid[None] - peaks[:, None]) / (u / 2), 0, 1)
        m_ce, m_cce = five_sets(ce, e), five_sets(cce, e)
        agg = np.zeros_like(grid)
        for r in range(5):
            for c in range(5):
                w = min(m_ce[r], m_cce[c])
                agg = np.maximum(agg, np.minimum(w, sets[LABELS5.index(TABLE_I[r][c][o])]))
        out.append(float((agg * grid).sum() / agg.sum()))
    return out


def test_input_sets_are_a_partition_with_shoulders() -> None:
    for x in np.linspace(-3 * E, 3 * E, 301):
        mu = five_sets(float(x), E)
        assert mu.sum() == pytest.approx(1.0)
        assert (mu >= 0).all() and (np.count_nonzero(mu) <= 2)
    np.testing.assert_allclose(five_sets(-E, E), [1, 0, 0, 0, 0])
    np.testing.assert_allclose(five_sets(-10 * E, E), [1, 0, 0, 0, 0])
    np.testing.assert_allclose(five_sets(E / 2, E), [0, 0, 0, 1, 0])
    np.testing.assert_allclose(five_sets(E / 4, E), [0, 0, 0.5, 0.5, 0])
    np.testing.assert_allclose(five_sets(7 * E, E), [0, 0, 0, 0, 1])


def test_table_cells_read_rows_ce_columns_cce() -> None:
    c = AdaptationController(e=E)  # u = 0.2: one PS (NS) label defuzzifies to +0.1 (-0.1)
    # CE ZE, CCE ZE: (PS, PS) -- heuristic 3, both increase.
    assert c.infer(0.0, 0.0) == pytest.approx((0.1, 0.1), abs=1e-9)
    # CE NB, CCE ZE: (NS, ZE).
    assert c.infer(-E, 0.0) == pytest.approx((-0.1, 0.0), abs=1e-9)
    # CE ZE, CCE NB: (ZE, ZE) -- which tells rows from columns.
    assert c.infer(0.0, -E) == pytest.approx((0.0, 0.0), abs=1e-9)
    # CE NS, CCE ZE: (PS, ZE); CE ZE, CCE NS: (PS, PS).
    assert c.infer(-E / 2, 0.0) == pytest.approx((0.1, 0.0), abs=1e-9)
    assert c.infer(0.0, -E / 2) == pytest.approx((0.1, 0.1), abs=1e-9)
    # CE PB, CCE PB: (NS, NS); a large |CE| decreases η whatever CCE is (heuristic 2).
    assert c.infer(E, E) == pytest.approx((-0.1, -0.1), abs=1e-9)
    for cce in np.linspace(-2 * E, 2 * E, 41):
        assert c.infer(3 * E, float(cce))[0] == pytest.approx(-0.1, abs=1e-9)
        assert c.infer(-3 * E, float(cce))[0] == pytest.approx(-0.1, abs=1e-9)


def test_centre_of_area_matches_a_naive_controller() -> None:
    c = AdaptationController(e=E, eta_span=0.3, alpha_span=0.1)
    rng = np.random.default_rng(0)
    for ce, cce in rng.normal(0.0, 0.6 * E, size=(300, 2)):
        got = c.infer(float(ce), float(cce))
        want = _reference(float(ce), float(cce), E, 0.3, 0.1)
        assert got[0] == pytest.approx(want[0], abs=1e-3 * 0.3)
        assert got[1] == pytest.approx(want[1], abs=1e-3 * 0.1)
        assert abs(got[0]) <= 0.15 + 1e-12 and abs(got[1]) <= 0.05 + 1e-12


def test_bad_values_are_refused() -> None:
    with pytest.raises(ValueError, match="e must be"):
        AdaptationController(e=0.0)
    with pytest.raises(ValueError, match="finite"):
        AdaptationController().infer(float("nan"), 0.0)


def test_default_e_reads_the_first_change_of_a_descent_as_small() -> None:
    """Fig. 5's e (our choice): the first error change on the Fig. 8 pair (DR at η = 0.2:
    the same for GDR and GDRFPA) must not count as a big change, or Table I's NB/PB rows
    brake the descent heuristic 1 says to speed up; the printed 0.005 does count it big."""
    from fuzzy_avoid.core.adaptation import E_DEFAULT, E_PAPER
    from fuzzy_avoid.experiments.fig8 import first_errors

    errors = first_errors(2)
    ce = errors[1] - errors[0]
    small = five_sets(ce, E_DEFAULT)[1:4].sum()  # NS + ZE + PS
    assert small > 0.5
    assert five_sets(ce, E_PAPER)[1:4].sum() == 0.0
    d_eta, _ = AdaptationController().infer(ce, 0.0)
    assert d_eta > 0  # "small and steady": η rises
