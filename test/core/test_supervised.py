"""core.supervised: DR / GDR / GDRFPA, ρ and unit invariance, projection, on-line ESE."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.drive import drive, held_out_blocks

from fuzzy_avoid.core.constants import J_CONVERGED, X_MAX, X_MIN, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.rulebase import coverage_gaps, infer_raw, paper_initial
from fuzzy_avoid.core.supervised import (
    ALPHA_BOUNDS,
    ETA_BOUNDS,
    MIN_GAP,
    PAPER_LITERAL_CENTRE_GAIN,
    SI,
    Learner,
    Settings,
    Units,
    ese_to_degrees,
    held_out_mask,
    project_breakpoints,
    steering_error_deg,
    train_online,
)

D1 = np.array([43.7, 43.7, 156.2, 156.2, 76.2]) / 100.0
Y2D1 = -0.2094
GRID = (0.05, 0.1, 0.2, 0.5)


def _feasible(xn: np.ndarray, gap: float = MIN_GAP, tol: float = 1e-12) -> bool:
    """Chain order x1 <= x2 <= ... <= x7, gaps x2 + w <= x3 and x5 + w <= x6, in [0, 1]."""
    need = np.array([0, gap, 0, 0, gap, 0])[:, None]
    return bool(
        (np.diff(xn, axis=0) >= need - tol).all() and xn.min() >= -tol and xn.max() <= 1 + tol
    )


def _random_pairs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.3, 2.3, size=(n, 5))
    y = np.clip(0.6 * np.tanh(2.0 * (np.minimum(d[:, 0], d[:, 1]) - np.minimum(d[:, 3], d[:, 4]))),
                Y2_MIN, Y2_MAX)
    return d, y


# ------------------------------------------------------------------ ρ and unit invariance


@pytest.mark.parametrize(("algorithm", "kappa"),
                         [("dr", 3.29), ("gdr", 3.29), ("gdrfpa", 3.29), ("gdrfpa", 1.0)])
def test_metres_and_centimetres_follow_the_same_normalised_trajectory(
    algorithm: str, kappa: float
) -> None:
    rb = paper_initial()
    d, y = _random_pairs(6, seed=1)
    d = np.vstack([D1, d])
    y = np.concatenate([[Y2D1], y])
    settings = Settings(algorithm=algorithm, eta=0.3, alpha=0.2,  # type: ignore[arg-type]
                        max_iterations=15, centre_gain=kappa)
    si = Learner(rb.breakpoints, rb.steer, units=SI, settings=settings)
    # Centimetres for distances and breakpoints, degrees for the steering output.
    cm = Units(X_MIN * 100, X_MAX * 100, math.degrees(Y2_MIN), math.degrees(Y2_MAX))
    other = Learner(rb.breakpoints * 100, np.degrees(rb.steer), units=cm, settings=settings)
    for dm, ym in zip(d, y, strict=True):
        ta: list = []
        tb: list = []
        ra = si.train_pair(dm, float(ym), trace=ta)
        rb_ = other.train_pair(dm * 100, math.degrees(float(ym)), trace=tb)
        assert ra.iterations == rb_.iterations and ra.iterations > 0
        np.testing.assert_allclose(ra.j, rb_.j, rtol=1e-9, atol=1e-15)
        for (xa, ba), (xb, bb) in zip(ta, tb, strict=True):
            np.testing.assert_allclose(xa, xb, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ba, bb, rtol=0, atol=1e-12)
    np.testing.assert_allclose(si.breakpoints * 100, other.breakpoints, atol=1e-9)
    np.testing.assert_allclose(np.degrees(si.steer), other.steer, atol=1e-9)


def test_physical_step_is_rho_for_breakpoints_and_one_for_centres() -> None:
    """One DR step, in physical units: Δx = -η ρ ∂J'/∂x, Δb = -η ∂J'/∂b (J' in rad²)."""
    rb = paper_initial()
    eta = 0.2
    learner = Learner(rb.breakpoints, rb.steer,
                      settings=Settings(algorithm="dr", eta=eta, centre_gain=1.0))
    learner.train_pair(D1, Y2D1, max_iterations=1)
    x0 = np.array(rb.breakpoints)
    b0 = np.array(rb.centres)

    def j_phys(x: np.ndarray, b: np.ndarray) -> float:
        y = infer_raw(x, b, D1[None])[0, 1]
        return 0.5 * (y - Y2D1) ** 2

    h = 1e-7
    dj_dx = np.zeros_like(x0)
    for r in range(7):
        for i in range(5):
            xp, xm = x0.copy(), x0.copy()
            xp[r, i] += h
            xm[r, i] -= h
            dj_dx[r, i] = (j_phys(xp, b0) - j_phys(xm, b0)) / (2 * h)
    dj_db = np.zeros(243)
    for j in np.flatnonzero(rb.firing_strengths(D1)):
        bp, bm = b0.copy(), b0.copy()
        bp[j, 1] += h
        bm[j, 1] -= h
        dj_db[j] = (j_phys(x0, bp) - j_phys(x0, bm)) / (2 * h)
    rho = (X_MAX - X_MIN) ** 2 / (Y2_MAX - Y2_MIN) ** 2
    assert SI.rho == pytest.approx(rho)
    # The physical step, then the projection (in normalised terms) of its result.
    span = X_MAX - X_MIN
    stepped = (x0 - eta * rho * dj_dx - X_MIN) / span
    assert not (project_breakpoints(stepped) == stepped).all()  # this step needs projecting
    np.testing.assert_allclose(learner.xn, project_breakpoints(stepped), rtol=0, atol=1e-9)
    np.testing.assert_allclose(learner.steer - rb.steer, -eta * dj_db, rtol=1e-5, atol=1e-10)
    assert np.abs(dj_dx).max() > 1e-3  # the step really moved something
    # The default, the paper's literal reading (ρ on b_2j too, in SI units): ρ times that.
    assert Settings().centre_gain == PAPER_LITERAL_CENTRE_GAIN == pytest.approx(rho)
    literal = Learner(rb.breakpoints, rb.steer, settings=Settings(algorithm="dr", eta=eta))
    literal.train_pair(D1, Y2D1, max_iterations=1)
    np.testing.assert_allclose(literal.steer - rb.steer, -eta * rho * dj_db, rtol=1e-5,
                               atol=1e-10)


# ---------------------------------------------------------------------------- projection


def test_projection_leaves_feasible_points_alone() -> None:
    xn = (paper_initial().breakpoints - X_MIN) / (X_MAX - X_MIN)
    assert project_breakpoints(xn) is xn


def _random_feasible(rng: np.random.Generator) -> np.ndarray:
    steps = rng.dirichlet(np.ones(8), size=5).T[:7] * (1 - 2 * MIN_GAP)
    z = np.cumsum(steps, axis=0)
    return z + np.array([0, 0, 1, 1, 1, 2, 2])[:, None] * MIN_GAP


def test_projection_is_the_euclidean_projection() -> None:
    """Optimality of p = P(v) on a convex set: (v - p)·(q - p) <= 0 for every feasible q."""
    rng = np.random.default_rng(3)
    for _ in range(300):
        v = rng.normal(0.5, 0.5, size=(7, 5))
        p = project_breakpoints(v)
        assert _feasible(p)
        assert coverage_gaps(X_MIN + (X_MAX - X_MIN) * p) == []
        for _ in range(20):
            q = _random_feasible(rng)
            assert _feasible(q)
            assert (((v - p) * (q - p)).sum(axis=0) <= 1e-12).all()


def test_projection_clips_when_only_a_bound_is_crossed() -> None:
    xn = (paper_initial().breakpoints - X_MIN) / (X_MAX - X_MIN)
    v = xn.copy()
    v[0, 1] = -0.2
    v[6, 3] = 1.3
    p = project_breakpoints(v)
    expected = xn.copy()
    expected[0, 1] = 0.0
    expected[6, 3] = 1.0
    np.testing.assert_allclose(p, expected, atol=1e-15)


@pytest.mark.parametrize("algorithm", ["dr", "gdr", "gdrfpa"])
def test_every_update_keeps_order_bounds_and_coverage(algorithm: str) -> None:
    rb = paper_initial()
    d, y = _random_pairs(60, seed=4)
    d[::7] = 0.3  # extreme pairs push breakpoints against x_min ...
    d[3::7] = 2.3  # ... and x_max
    y[::5] = Y2_MAX
    learner = Learner(rb.breakpoints, rb.steer,
                      settings=Settings(algorithm=algorithm, eta=1.0, alpha=0.9))  # type: ignore[arg-type]
    for dm, ym in zip(d, y, strict=True):
        trace: list = []
        learner.train_pair(dm, float(ym), trace=trace)
        for xn, bn in trace:
            assert _feasible(xn)
            assert (bn >= 0).all() and (bn <= 1).all()
    assert coverage_gaps(learner.breakpoints) == []


# -------------------------------------------------------------------- the Fig. 8 pair


def _iterations(algorithm: str, eta: float, alpha: float) -> int:
    rb = paper_initial()
    s = Settings(algorithm=algorithm, eta=eta, alpha=alpha, max_iterations=5000)  # type: ignore[arg-type]
    r = Learner(rb.breakpoints, rb.steer, settings=s).train_pair(D1, Y2D1)
    assert r.converged and r.j[-1] <= J_CONVERGED and all(j > J_CONVERGED for j in r.j[:-1])
    assert len(r.j) == r.iterations + 1
    return r.iterations


def test_fig8_order_gdrfpa_fewer_than_gdr_fewer_than_dr() -> None:
    n = {a: _iterations(a, 0.2, 0.2) for a in ("dr", "gdr", "gdrfpa")}
    assert n["gdrfpa"] < n["gdr"] < n["dr"], n


def test_gdrfpa_is_less_sensitive_to_eta_and_alpha_than_gdr() -> None:
    gdr = [_iterations("gdr", e, a) for e in GRID for a in GRID]
    fpa = [_iterations("gdrfpa", e, a) for e in GRID for a in GRID]
    assert np.std(fpa) < np.std(gdr)
    assert max(fpa) - min(fpa) < max(gdr) - min(gdr)


def test_dr_ignores_alpha_and_decreases_j() -> None:
    rb = paper_initial()
    runs = [
        Learner(rb.breakpoints, rb.steer,
                settings=Settings(algorithm="dr", eta=0.2, alpha=a, max_iterations=5000)
                ).train_pair(D1, Y2D1)
        for a in (0.0, 0.5)
    ]
    assert runs[0].j == runs[1].j
    assert all(b < a for a, b in zip(runs[0].j, runs[0].j[1:], strict=False))


def test_gdrfpa_keeps_rates_within_bounds() -> None:
    rb = paper_initial()
    for eta, alpha in ((0.05, 0.05), (0.5, 0.5), (1.0, 0.9)):
        r = Learner(rb.breakpoints, rb.steer,
                    settings=Settings(algorithm="gdrfpa", eta=eta, alpha=alpha,
                                      max_iterations=5000)
                    ).train_pair(D1, Y2D1, record_rates=True)
        assert r.converged
        assert ETA_BOUNDS[0] <= min(r.eta) and max(r.eta) <= ETA_BOUNDS[1]
        assert ALPHA_BOUNDS[0] <= min(r.alpha) and max(r.alpha) <= ALPHA_BOUNDS[1]
        assert len(set(r.eta)) > 3  # it does adapt


def test_iteration_limit() -> None:
    rb = paper_initial()
    r = Learner(rb.breakpoints, rb.steer, settings=Settings(algorithm="dr")).train_pair(D1, Y2D1)
    assert r.iterations == 20 and not r.converged and len(r.j) == 20


# ------------------------------------------------------------------------- on-line


def test_online_ese_is_exact_and_reported_every_k() -> None:
    rb = paper_initial()
    d, y = _random_pairs(230, seed=5)
    seen = []
    res = train_online(rb, d, y, report_every=50, progress=lambda n, e: seen.append((n, e)))
    assert list(res.ese_at) == [50, 100, 150, 200, 230]
    assert [n for n, _ in seen] == [50, 100, 150, 200, 230]
    # Final ESE from scratch, with RuleBase.infer one pair at a time.
    out = np.array([res.rulebase.infer(dm)[1] for dm in d])
    j = 0.5 * ((out - y) / (Y2_MAX - Y2_MIN)) ** 2
    assert res.final_ese == pytest.approx(j.mean(), rel=1e-9)
    assert res.final_error_deg == pytest.approx(ese_to_degrees(j.mean()))
    np.testing.assert_array_equal(res.rulebase.speed, rb.speed)
    assert (res.iterations <= 20).all() and res.iterations.sum() > 0
    assert res.converged.any()


def test_ese_to_degrees_matches_the_paper() -> None:
    assert ese_to_degrees(0.002335) == pytest.approx(4.1, abs=0.05)
    assert ese_to_degrees(J_CONVERGED) == pytest.approx(0.1, abs=0.001)


@pytest.mark.parametrize("algorithm", ["gdrfpa", "gdr", "dr"])
def test_online_training_lowers_held_out_error_on_a_demonstration_drive(algorithm: str) -> None:
    """A demonstrator drives through a room; every 5th block of 100 pairs is held out."""
    _, d, y = drive(2500, seed=0)
    held = held_out_blocks(len(y))
    rb = paper_initial()
    before = steering_error_deg(rb, d[held], y[held])
    res = train_online(rb, d[~held], y[~held], settings=Settings(algorithm=algorithm))  # type: ignore[arg-type]
    after = steering_error_deg(res.rulebase, d[held], y[held])
    assert after < 0.8 * before, (before, after)


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="algorithm"):
        Settings(algorithm="sgd")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="eta"):
        Settings(eta=0.0)
    with pytest.raises(ValueError, match="alpha"):
        Settings(alpha=1.0)
    with pytest.raises(ValueError, match="y2d"):
        train_online(paper_initial(), np.zeros((3, 5)), np.zeros(2))


def test_held_out_mask_takes_whole_blocks_within_groups() -> None:
    groups = np.array([0] * 230 + [1] * 170)
    mask = held_out_mask(400, 0.25, seed=3, block=50, groups=groups)
    # Blocks: bag 0 has 5 (the last one 30 pairs), bag 1 has 4 -> round(0.25 * 9) = 2 blocks.
    starts = [0, 50, 100, 150, 200, 230, 280, 330, 380]
    ends = [50, 100, 150, 200, 230, 280, 330, 380, 400]
    chosen = [bool(mask[a]) for a in starts]
    assert sum(chosen) == 2
    for a, b, c in zip(starts, ends, chosen, strict=True):
        assert (mask[a:b] == c).all()
    assert (held_out_mask(400, 0.25, seed=3, block=50, groups=groups) == mask).all()
    assert not held_out_mask(400, 0.0).any()
    with pytest.raises(ValueError, match="fraction"):
        held_out_mask(10, 1.0)
