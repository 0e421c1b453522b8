"""The modified Sutton-Barto learner, one equation at a time, on hand-computed steps.

Setting used throughout: the paper's initial rule base (Table II breakpoints x1 = x2 =
0.40, x3 = x4 = x5 = 1.20, x6 = x7 = 2.00 m for every input).  With d = (0.8, 2.2, 2.2,
2.2, 2.2) input 1 is half VN, half NR and inputs 2-5 are fully FR, so exactly two rules
fire, each with mu = 0.5: rule 80 (VN FR FR FR FR) and rule 161 (NR FR FR FR FR).  With d
all 2.2 only rule 242 fires (mu = 1).  Table IV in SI: lambda 0.5, beta 0.8, alpha 0.8,
delta 0.85, gamma 0.95, xi 1.5, k 0.2, f1 0.15 m/s, f2 pi/5, a1 0.03 m/s, a2 pi/50.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.constants import RULE_COUNT
from fuzzy_avoid.core.reinforcement import (
    R_FAIL,
    R_OK,
    ReinforcementLearner,
    RLParams,
    bistable,
    centres_from_weights,
    external_reinforcement,
    spg_sigma,
)
from fuzzy_avoid.core.rulebase import paper_initial

TWO_RULES = np.array([0.8, 2.2, 2.2, 2.2, 2.2])  # rules 80 and 161, mu = 0.5 each
ALL_FAR = np.array([2.2, 2.2, 2.2, 2.2, 2.2])  # rule 242, mu = 1
J_A, J_B, J_FAR = 80, 161, 242


def quiet(**changes: object) -> RLParams:
    """Table IV without SPG noise and with v starting at exactly 0 (for exact sums)."""
    base = {"spg": False, "v_init": 0.0}
    base.update(changes)
    return RLParams(**base)  # type: ignore[arg-type]


def learner(params: RLParams | None = None, n: int = 1, seed: int = 1) -> ReinforcementLearner:
    return ReinforcementLearner(paper_initial(), n, params or quiet(), seed=seed)


# -- constants derived from Table IV -------------------------------------------------------


def test_table_iv_defaults_in_si_and_vmax() -> None:
    p = RLParams()
    assert (p.a1, p.b1, p.f1) == (0.03, 0.15, 0.15)
    assert p.a2 == pytest.approx(math.pi / 50) and p.f2 == pytest.approx(math.pi / 5)
    assert (p.lam, p.beta, p.alpha, p.tau, p.delta, p.gamma, p.k, p.xi) == (
        0.5, 0.8, 0.8, 0.25, 0.85, 0.95, 0.2, 1.5)
    # V_max = b1 + f1/(k+1) = 0.15 + 0.15/1.2 = 0.275 m/s; danger = 0.30 + 0.275*0.3
    assert p.v_max == pytest.approx(0.275)
    assert p.danger_distance == pytest.approx(0.3825)


@pytest.mark.parametrize("change", [{"alpha": 0.0}, {"lam": 1.0}, {"gamma": 1.0},
                                    {"tau": 1.5}, {"eligibility": "other"}, {"k": -1.0}])
def test_parameters_out_of_range_are_refused(change: dict[str, object]) -> None:
    with pytest.raises(ValueError, match="RL parameter"):
        RLParams(**change)  # type: ignore[arg-type]


# -- eq. (8): rule traces --------------------------------------------------------------------


def test_eq8_rule_trace() -> None:
    lrn = learner()
    lrn.step(TWO_RULES)
    # mu_bar(1) = 0.5 * 0 + 0.5 * mu(0): 0.25 on rules 80 and 161
    assert lrn.state.mubar[0, J_A] == pytest.approx(0.25)
    assert lrn.state.mubar[0, J_B] == pytest.approx(0.25)
    lrn.step(ALL_FAR)
    # mu_bar(2) = 0.5 * mu_bar(1) + 0.5 * mu(1)
    assert lrn.state.mubar[0, J_A] == pytest.approx(0.125)
    assert lrn.state.mubar[0, J_FAR] == pytest.approx(0.5)
    assert lrn.state.mubar[0].sum() == pytest.approx(0.75)


# -- eq. (9): external reinforcement -------------------------------------------------------


def test_eq9_reinforcement_threshold_and_collision() -> None:
    danger = RLParams().danger_distance  # 0.3825 m
    d = np.array([[0.39, 2, 2, 2, 2], [2, 2, 0.38, 2, 2], [2.2] * 5, [2.2] * 5])
    collided = np.array([False, False, False, True])
    r = external_reinforcement(d, collided, danger)
    assert r.tolist() == [R_OK, R_FAIL, R_OK, R_FAIL] == [0.05, -1.0, 0.05, -1.0]


def test_eq9_same_reinforcement_for_both_outputs() -> None:
    lrn = learner()
    lrn.step(ALL_FAR)
    lrn.step(np.array([2.2, 2.2, 0.35, 2.2, 2.2]))
    assert lrn.last is not None
    assert lrn.last.r.tolist() == [-1.0]
    # both ACEs got r = -1: with equal v and p_prev their r^ are equal
    assert lrn.last.rhat[0, 0] == lrn.last.rhat[0, 1]


# -- eq. (13): the bistable prediction --------------------------------------------------------


def test_eq13_bistable_function_values() -> None:
    # G(x) = 2/(1+exp(1.5 x)) - 1: G(0) = 0, G(1) = 2/(1+4.481689) - 1 = -0.635149
    assert bistable(0.0, 1.5) == 0.0
    assert bistable(1.0, 1.5) == pytest.approx(2 / (1 + math.exp(1.5)) - 1)
    assert bistable(1.0, 1.5) == pytest.approx(-0.635149, abs=1e-6)
    assert bistable(-1.0, 1.5) == pytest.approx(0.635149, abs=1e-6)
    assert bistable(1e6, 1.5) == -1.0 and bistable(-1e6, 1.5) == 1.0  # no overflow


def test_eq13_prediction_is_g_of_weighted_firing() -> None:
    lrn = learner()
    lrn.state.v[0, 0, J_A] = 1.0
    lrn.state.v[0, 0, J_B] = 3.0
    lrn.state.v[0, 1, J_FAR] = 5.0  # not firing: no effect
    lrn.step(TWO_RULES)
    assert lrn.last is not None
    # sum_j v_1j mu_j = 0.5*1 + 0.5*3 = 2 -> G(2) = 2/(1+e^3) - 1 = -0.905148
    assert lrn.last.p[0, 0] == pytest.approx(2 / (1 + math.exp(3.0)) - 1)
    assert lrn.last.p[0, 0] == pytest.approx(-0.905148, abs=1e-6)
    assert lrn.last.p[0, 1] == 0.0


# -- eq. (12): internal reinforcement -------------------------------------------------------


def test_eq12_td_error() -> None:
    lrn = learner()
    lrn.state.v[0, :, J_FAR] = -1.0  # p(t) = G(-1) = 0.635149 for both ACEs
    lrn.state.p_prev[0] = [0.2, -0.3]
    lrn.step(ALL_FAR)
    assert lrn.last is not None
    g = 2 / (1 + math.exp(-1.5)) - 1
    # r^ = r + gamma p(t) - p(t-1) = 0.05 + 0.95 * 0.635149 - p(t-1)
    assert lrn.last.rhat[0].tolist() == pytest.approx([0.05 + 0.95 * g - 0.2,
                                                       0.05 + 0.95 * g + 0.3])
    assert lrn.state.p_prev[0].tolist() == pytest.approx([g, g])  # p(t) kept for t+1


def test_first_step_has_zero_previous_prediction_and_traces() -> None:
    lrn = learner()
    lrn.state.v[0, :, J_FAR] = -1.0
    lrn.step(ALL_FAR)
    assert lrn.last is not None
    g = 2 / (1 + math.exp(-1.5)) - 1
    assert lrn.last.rhat[0, 0] == pytest.approx(0.05 + 0.95 * g)  # p(-1) = 0
    assert lrn.last.dw_norm.tolist() == [[0.0, 0.0]]  # e(0) = 0: nothing to update


# -- eq. (14), and G's sign checked on a hand-computed step ---------------------------------


def _critic_step(update: str) -> tuple[float, float, float]:
    """State A (rule 242) with p(A) = 0, then state B (rules 80/161) with r = 0.05.

    Returns (r^ of the transition, p(A) before, p(A) after the update).
    """
    lrn = learner(quiet(critic_update=update))
    lrn.step(ALL_FAR)  # t = 0 in A: mu_bar(1) = 0.5 on rule 242
    p_before = float(bistable(lrn.state.v[0, 0] @ np.eye(243)[J_FAR], 1.5))
    lrn.step(TWO_RULES)  # t = 1 in B: r^ = 0.05 + 0.95 * 0 - 0 = 0.05
    assert lrn.last is not None
    rhat = float(lrn.last.rhat[0, 0])
    p_after = float(bistable(lrn.state.v[0, 0, J_FAR], 1.5))
    return rhat, p_before, p_after


def test_eq14_ace_update_by_hand_and_sign_of_g() -> None:
    rhat, p_before, p_after = _critic_step("gradient")
    assert rhat == pytest.approx(0.05)
    # v_242 += -beta r^ mu_bar = -0.8 * 0.05 * 0.5 = -0.02 (G is decreasing: sign of G')
    lrn = learner()
    lrn.step(ALL_FAR)
    lrn.step(TWO_RULES)
    assert lrn.state.v[0, 0, J_FAR] == pytest.approx(-0.02)
    assert lrn.state.v[0, 1, J_FAR] == pytest.approx(-0.02)
    # p(A) = G(-0.02) = tanh(0.015) = +0.015: it moved toward its target 0.05 (r^ > 0)
    assert p_before == 0.0
    assert p_after == pytest.approx(math.tanh(0.015))
    assert abs(0.05 - p_after) < abs(0.05 - p_before)


def test_eq14_printed_literally_moves_the_critic_away_from_its_target() -> None:
    rhat, p_before, p_after = _critic_step("printed")
    assert rhat == pytest.approx(0.05)
    # literal eq. 14: v += +0.02 -> p(A) = G(0.02) = -0.015, away from the target 0.05
    assert p_after == pytest.approx(-math.tanh(0.015))
    assert abs(0.05 - p_after) > abs(0.05 - p_before)


def test_critic_converges_to_discounted_return_with_default_sign() -> None:
    """A one-state world with r = 0.05 every step: p -> 0.05 / (1 - 0.95) = 1 -> G limit.

    z = sum gamma^k r = 1.0, which G can only approach; check the prediction grows
    toward it monotonically with the default update and runs the other way if literal.
    """
    for update, sign in (("gradient", 1.0), ("printed", -1.0)):
        lrn = learner(quiet(critic_update=update))
        ps = []
        for _ in range(300):
            lrn.step(ALL_FAR)
            assert lrn.last is not None
            ps.append(float(lrn.last.p[0, 0]))
        assert sign * ps[-1] > 0.5
        assert sign * ps[-1] > sign * ps[50]


# -- eq. (15) and (16): ASE weights and eligibility ------------------------------------------


def test_eq16_eligibility_printed_form_uses_applied_action() -> None:
    lrn = learner()
    y = lrn.step(TWO_RULES)
    # no noise: y' = y = (0.15, mean of the two steering centres)
    steer = paper_initial().steer
    assert y.tolist() == pytest.approx([0.15, 0.5 * (steer[J_A] + steer[J_B])])
    # e(1) = 0.85 * 0 + 0.15 * y'_m * mu_j
    assert lrn.state.e[0, 0, J_A] == pytest.approx(0.15 * 0.15 * 0.5)
    assert lrn.state.e[0, 1, J_B] == pytest.approx(0.15 * y[1] * 0.5)
    assert np.count_nonzero(lrn.state.e) == 4
    y2 = lrn.step(ALL_FAR)
    # e(2) = 0.85 e(1) + 0.15 y'(1) mu(1)
    assert lrn.state.e[0, 0, J_A] == pytest.approx(0.85 * 0.15 * 0.15 * 0.5)
    assert lrn.state.e[0, 1, J_FAR] == pytest.approx(0.15 * y2[1] * 1.0)


def test_eq16_perturbation_form_uses_applied_minus_recommended() -> None:
    params = RLParams(eligibility="perturbation", v_init=0.0)
    lrn = learner(params, seed=3)
    lrn.state.rhat[:] = 0.0
    lrn.step(TWO_RULES)
    assert lrn.last is not None
    pert = lrn.last.applied[0] - lrn.last.y[0]
    assert np.abs(pert).min() > 0  # the SPG did perturb (sigma = a (1 - tau) at r^ = 0)
    assert lrn.state.e[0, 0, J_A] == pytest.approx(0.15 * pert[0] * 0.5)
    assert lrn.state.e[0, 1, J_B] == pytest.approx(0.15 * pert[1] * 0.5)


def test_eq15_ase_update_by_hand() -> None:
    lrn = learner()
    y0 = lrn.step(TWO_RULES)  # e(1) on rules 80/161
    e1 = lrn.state.e.copy()
    lrn.step(np.array([0.35, 2.2, 2.2, 2.2, 2.2]))  # danger: r = -1
    assert lrn.last is not None
    # p(0) = p(1) = 0 (v = 0): r^ = -1 + 0 - 0 = -1; omega(2) = 0 + 0.8 * (-1) * e(1)
    assert lrn.last.rhat[0].tolist() == [-1.0, -1.0]
    assert lrn.state.w[0, 0, J_A] == pytest.approx(-0.8 * 0.15 * 0.15 * 0.5)
    assert lrn.state.w[0, 1, J_B] == pytest.approx(-0.8 * 0.15 * y0[1] * 0.5)
    np.testing.assert_allclose(lrn.state.w, -0.8 * e1)
    # ||Δω_m|| of this step
    assert lrn.last.dw_norm[0].tolist() == pytest.approx(
        [0.8 * np.linalg.norm(e1[0, 0]), 0.8 * np.linalg.norm(e1[0, 1])])
    assert lrn.state.se[0].tolist() == pytest.approx(lrn.last.dw_norm[0].tolist())


# -- eq. (17): centres -------------------------------------------------------------------------


def test_eq17_centres_by_hand() -> None:
    base = np.zeros((2, 243))
    base[1] = 0.1
    w = np.zeros((1, 2, 243))
    w[0, 0, :3] = [1.0, -0.5, 0.25]  # max |omega| = 1
    f = np.array([0.15, math.pi / 5])
    b = centres_from_weights(base, w, f, 0.2)
    # b = b0 + omega f / (k max + |omega|)
    assert b[0, 0, 0] == pytest.approx(0.15 / 1.2)  # the bound f/(k+1) at the largest omega
    assert b[0, 0, 1] == pytest.approx(-0.5 * 0.15 / 0.7)
    assert b[0, 0, 2] == pytest.approx(0.25 * 0.15 / 0.45)
    assert (b[0, 0, 3:] == 0.0).all()  # omega = 0 -> b = b0
    # output 2: all omega are 0 -> 0/0, defined as b_mj = b_m
    assert (b[0, 1] == 0.1).all()


def test_eq17_centres_never_leave_their_range() -> None:
    rng = np.random.default_rng(5)
    w = rng.normal(size=(4, 2, 243)) * 10.0 ** rng.integers(-6, 6, size=(4, 2, 1))
    b = centres_from_weights(np.zeros((2, 243)), w, np.array([0.15, 0.6]), 0.2)
    assert np.abs(b[:, 0]).max() <= 0.15 / 1.2 + 1e-15
    assert np.abs(b[:, 1]).max() <= 0.6 / 1.2 + 1e-15


def test_learner_starts_from_b1_and_supervised_steering() -> None:
    init = paper_initial()
    lrn = learner()
    b = lrn.centres()[0]
    assert (b[0] == 0.15).all()  # the paper's initial rule base: b_1 = 15 cm/s everywhere
    np.testing.assert_array_equal(b[1], init.steer)  # b_2 = B_2j
    rb = lrn.rulebase()
    np.testing.assert_array_equal(rb.breakpoints, init.breakpoints)  # frozen
    assert rb.provenance["made_by"] == "fuzzy_avoid.core.reinforcement"


def test_eq17_speed_base_is_the_initial_rule_bases_speeds() -> None:
    """b_1 of eq. (17) is the initial speed centre of each rule, not the constant 0.15."""
    init = paper_initial()
    speeds = np.linspace(0.05, 0.275, RULE_COUNT)
    rb0 = init.replace(speed=speeds)
    lrn = ReinforcementLearner(rb0, 1, quiet(), seed=1)
    np.testing.assert_array_equal(lrn.centres()[0, 0], speeds)  # step 0: the initial rule base
    np.testing.assert_array_equal(lrn.rulebase().speed, speeds)
    y = lrn.step(ALL_FAR)  # only rule 242 fires: y1 is its own speed centre
    assert y[0] == pytest.approx(speeds[J_FAR])
    # eq. 17 moves each centre within f_1/(k+1) of its own base
    lrn.state.w[0, 0] = np.linspace(-1.0, 1.0, RULE_COUNT)
    moved = lrn.centres()[0, 0] - speeds
    assert np.abs(moved).max() <= 0.15 / 1.2 + 1e-12 and moved[0] < 0 < moved[-1]


def test_centres_stay_in_the_universe_so_the_rule_base_can_be_saved(tmp_path: Path) -> None:
    """From centres already at the universe's bounds, eq. (17) alone would leave it (issue:
    train-rl --init default wrote nothing: rules[148].steer outside ±60°)."""
    from fuzzy_avoid.files.rulebase_json import STEER_BOUNDS, load_rulebase, save_rulebase

    init = paper_initial()
    steer = np.where(np.arange(RULE_COUNT) % 2 == 0, STEER_BOUNDS[1], STEER_BOUNDS[0])
    lrn = ReinforcementLearner(init.replace(steer=steer, speed=np.full(RULE_COUNT, 0.5)), 1,
                               quiet(), seed=1)
    lrn.state.w[0] = np.where(np.arange(RULE_COUNT) % 2 == 0, 1.0, -1.0)[None, :]
    b = lrn.centres()[0]
    assert b[1].max() == STEER_BOUNDS[1] and b[1].min() == STEER_BOUNDS[0]
    assert b[0].max() == 0.5 and b[0].min() >= 0.0
    path = save_rulebase(lrn.rulebase(), tmp_path / "rb.json")
    np.testing.assert_array_equal(load_rulebase(path).steer, b[1])
    # the learner acts with the same (clipped) centres it saves
    y = lrn.step(ALL_FAR)
    assert y[1] == pytest.approx(max(min(b[1, J_FAR], math.radians(30)), -math.radians(30)))


def test_eq9_failures_count_entries_into_the_zone() -> None:
    lrn = learner()
    near = np.array([0.35, 2.2, 2.2, 2.2, 2.2])  # d_1 < 0.3825: r = -1
    assert lrn.zone_entries(near).tolist() == [False]  # t = 0: it started there
    for d, hit, want in ((ALL_FAR, False, 0), (near, False, 1), (near, False, 1),
                         (ALL_FAR, False, 1), (near, False, 2), (ALL_FAR, True, 2),
                         (ALL_FAR, False, 2), (ALL_FAR, True, 3)):
        entering = bool(lrn.zone_entries(d)[0])
        assert entering == (d is near and not lrn.state.in_zone[0])
        lrn.step(d, collided=[hit])
        assert lrn.state.failures.tolist() == [want]
    assert lrn.state.collisions.tolist() == [2]


def test_a_zone_failure_is_terminal_but_not_a_collision() -> None:
    lrn = learner(quiet(failure="zone"))
    lrn.state.v[0, :, J_FAR] = -1.0
    lrn.step(ALL_FAR)
    lrn.step(ALL_FAR)
    p_prev = lrn.state.p_prev.copy()
    lrn.step(TWO_RULES, failed=[True])  # entered the zone; the driver moved the robot back
    assert lrn.last is not None
    assert lrn.last.r[0] == -1.0
    np.testing.assert_allclose(lrn.last.rhat[0], -1.0 - p_prev[0])  # no gamma p(t) term
    assert lrn.state.mubar[0, J_FAR] == 0.0 and lrn.state.trial_steps.tolist() == [0]
    assert lrn.state.collisions.tolist() == [0] and lrn.state.failures.tolist() == [1]
    with pytest.raises(ValueError, match="failure"):
        RLParams(failure="touch")  # type: ignore[arg-type]


def test_action_is_eq3_of_the_current_centres() -> None:
    lrn = learner()
    lrn.state.w[0, 0, J_A] = 2.0  # b_1,80 = 0.15 + 2 * 0.15 / (0.4 + 2) = 0.275
    lrn.state.w[0, 1, J_B] = -1.0  # max is per output: b_2,161 = B - f2 / (0.2 + 1)
    y = lrn.step(TWO_RULES)
    steer = paper_initial().steer
    # rule 161 has omega_1 = 0: b_1,161 = b_1 = 0.15
    assert y[0] == pytest.approx(0.5 * 0.275 + 0.5 * 0.15)
    b2 = steer[J_B] - math.pi / 5 / 1.2
    assert y[1] == pytest.approx(0.5 * steer[J_A] + 0.5 * b2)
    np.testing.assert_allclose(lrn.rulebase().infer(TWO_RULES), y, rtol=1e-12)


# -- eq. (18): the stochastic perturbation generator ----------------------------------------


def test_eq18_sigma_by_hand() -> None:
    a = np.array([0.03, math.pi / 50])
    rhat = np.array([[0.0, -1.0], [2.0, 0.5], [0.0, 0.0]])
    tau = np.array([0.25, 0.25, 1.0])
    s = spg_sigma(rhat, a, tau, 1.0)
    assert s[0].tolist() == pytest.approx([0.03 * 0.75, math.pi / 50 * (math.e - 0.25)])
    # e^-2 = 0.135 < 0.25: no perturbation; e^-0.5 = 0.607 > 0.25
    assert s[1].tolist() == pytest.approx([0.0, math.pi / 50 * (math.exp(-0.5) - 0.25)])
    assert s[2].tolist() == [0.0, 0.0]  # tau = 1 and r^ = 0: e^0 = 1 is not > 1


def test_eq18_applied_action_is_gaussian_around_recommended() -> None:
    lrn = learner(RLParams(v_init=0.0), seed=11)
    expected_noise = np.random.default_rng(11)
    expected_noise.uniform(size=(1, 2, 243))  # v's initial draw (all zero here, same stream)
    z = expected_noise.standard_normal((1, 2))
    lrn.state.p_prev[0] = [0.5, 0.5]  # r^ = 0.05 - 0.5 = -0.45 on the first step
    out = lrn.step(ALL_FAR)
    assert lrn.last is not None
    sig = np.array([0.03, math.pi / 50]) * (math.exp(0.45) - 0.25)
    np.testing.assert_allclose(lrn.last.sigma[0], sig)
    lim = math.radians(30)
    expected = np.clip(lrn.last.y[0] + sig * z[0], [0.0, -lim], [0.275, lim])
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-15)
    assert out[0] != lrn.last.y[0, 0]  # the speed was perturbed (and not clipped)


def test_applied_action_is_clipped_to_the_robot_limits() -> None:
    lrn = learner(RLParams(a1=10.0, a2=10.0, v_init=0.0), n=64, seed=2)
    out = lrn.step(np.tile(ALL_FAR, (64, 1)))
    assert out[:, 0].min() >= 0.0 and out[:, 0].max() <= 0.275
    assert np.abs(out[:, 1]).max() <= math.radians(30) + 1e-12
    assert (out[:, 0] == 0.0).any() and (out[:, 0] == 0.275).any()
    np.testing.assert_allclose(lrn.state.e[:, 0, J_FAR], 0.15 * out[:, 0])  # clipped y'


def test_no_spg_means_no_perturbation() -> None:
    lrn = learner(RLParams(spg=False), seed=4)
    lrn.state.p_prev[0] = [1.0, 1.0]  # a bad surprise would give a large sigma
    out = lrn.step(TWO_RULES)
    assert lrn.last is not None
    assert lrn.last.sigma.tolist() == [[0.0, 0.0]]
    np.testing.assert_array_equal(out, lrn.last.y[0])


# -- trials ---------------------------------------------------------------------------------


def test_collision_is_terminal_and_starts_a_new_trial() -> None:
    lrn = learner()
    lrn.state.v[0, :, J_FAR] = -1.0  # p(A) = G(-1) = 0.635
    lrn.step(ALL_FAR)
    lrn.step(ALL_FAR)
    e_before = lrn.state.e.copy()
    w_before = lrn.state.w.copy()
    mubar_before = lrn.state.mubar.copy()
    v_before = float(lrn.state.v[0, 0, J_FAR])
    p_prev = lrn.state.p_prev.copy()
    out = lrn.step(TWO_RULES, collided=[True])  # backtracked state, collision reported
    assert lrn.last is not None
    # terminal: r^ = -1 + gamma * 0 - p(t-1)
    np.testing.assert_allclose(lrn.last.rhat[0], -1.0 - p_prev[0])
    # the failure updates the ended trial's rules ...
    np.testing.assert_allclose(
        lrn.state.w[0], w_before[0] + 0.8 * lrn.last.rhat[0][:, None] * e_before[0],
        atol=1e-15, rtol=1e-12)
    assert lrn.state.v[0, 0, J_FAR] == pytest.approx(
        v_before - 0.8 * lrn.last.rhat[0, 0] * mubar_before[0, J_FAR])
    # ... and then the traces restart from the backtracked state alone
    assert lrn.state.mubar[0, J_FAR] == 0.0
    assert lrn.state.mubar[0, J_A] == pytest.approx(0.25)
    assert lrn.state.e[0, 0, J_FAR] == 0.0
    assert lrn.state.e[0, 0, J_A] == pytest.approx(0.15 * out[0] * 0.5)
    # p(t-1) for the next step is the backtracked state's prediction (v = 0 there)
    assert lrn.state.p_prev[0].tolist() == [0.0, 0.0]
    assert lrn.state.collisions.tolist() == [1] and lrn.state.trial_steps.tolist() == [0]


# -- vectorisation ----------------------------------------------------------------------------


def test_batch_of_learners_equals_independent_learners() -> None:
    rng = np.random.default_rng(0)
    n, steps = 3, 40
    ds = rng.uniform(0.3, 2.3, size=(steps, n, 5))
    hits = rng.random((steps, n)) < 0.08
    batch = learner(n=n)
    singles = [learner() for _ in range(n)]
    for t in range(steps):
        out = batch.step(ds[t], hits[t])
        for i, single in enumerate(singles):
            np.testing.assert_allclose(single.step(ds[t, i], hits[t, i : i + 1]), out[i],
                                       rtol=1e-13, atol=1e-15)
    for i, single in enumerate(singles):
        for name in ("w", "v", "e", "mubar", "p_prev", "se"):
            np.testing.assert_allclose(getattr(batch.state, name)[i],
                                       getattr(single.state, name)[0], rtol=1e-12,
                                       atol=1e-15)


def test_per_run_tau() -> None:
    lrn = learner(RLParams(v_init=0.0), n=2)
    lrn2 = ReinforcementLearner(paper_initial(), 2, RLParams(v_init=0.0), seed=1,
                                taus=[0.0, 1.0])
    assert lrn.tau.tolist() == [0.25, 0.25]
    lrn2.step(np.tile(ALL_FAR, (2, 1)))
    assert lrn2.last is not None
    # r^ = 0.05 (p = 0): sigma = a (e^-0.05 - tau): positive for tau 0, zero for tau 1
    assert lrn2.last.sigma[0, 1] == pytest.approx(math.pi / 50 * math.exp(-0.05))
    assert lrn2.last.sigma[1].tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match="tau"):
        ReinforcementLearner(paper_initial(), 2, taus=[0.1, 0.2, 0.3])


def test_bad_inputs_are_refused_with_a_clear_message() -> None:
    lrn = learner(n=2)
    with pytest.raises(ValueError, match=r"shape \(2, 5\)"):
        lrn.step(np.ones((3, 5)))
    with pytest.raises(ValueError, match="finite"):
        lrn.step(np.array([[1, 1, 1, 1, np.nan], [1, 1, 1, 1, 1.0]]))
    with pytest.raises(ValueError, match="collided"):
        lrn.step(np.ones((2, 5)), [True])


def test_single_input_fast_path_equals_rulebase_firing_strengths() -> None:
    from fuzzy_avoid.core.reinforcement import _FrozenFiring
    from fuzzy_avoid.core.rulebase import firing_strengths

    rng = np.random.default_rng(8)
    x = np.sort(rng.uniform(0.3, 2.2, size=(7, 5)), axis=0)  # a valid, learned-looking set
    fast = _FrozenFiring(x)
    ds = np.vstack([rng.uniform(0.2, 2.4, size=(200, 5)), x[:5]])  # also on breakpoints
    for d in ds:
        np.testing.assert_array_equal(fast(d[None]), firing_strengths(x, d[None]))
    np.testing.assert_array_equal(fast(ds), firing_strengths(x, ds))


def test_new_trial_forgets_traces_without_a_failure_signal() -> None:
    lrn = learner(n=2)
    lrn.state.v[:, :, J_FAR] = -1.0
    for _ in range(3):
        lrn.step(np.tile(ALL_FAR, (2, 1)))
    w, v = lrn.state.w.copy(), lrn.state.v.copy()
    lrn.new_trial([1])
    assert not lrn.state.e[1].any() and not lrn.state.mubar[1].any()
    assert lrn.state.p_prev[1].tolist() == [0.0, 0.0] and lrn.state.trial_steps[1] == 0
    assert lrn.state.e[0].any() and lrn.state.p_prev[0].any()  # the other run is untouched
    np.testing.assert_array_equal(lrn.state.w, w)  # no update, no failure counted
    np.testing.assert_array_equal(lrn.state.v, v)
    assert lrn.state.collisions.tolist() == [0, 0]
    lrn.step(np.tile(ALL_FAR, (2, 1)))
    assert lrn.last is not None
    assert lrn.last.dw_norm[1].tolist() == [0.0, 0.0]  # nothing before the move is credited
