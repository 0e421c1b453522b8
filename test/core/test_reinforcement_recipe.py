"""The learner's readings beyond the paper's: shared weights, the SPG-draw eligibility,
additive centres, the progress reward, zone-entry failures, annealing (RLParams).

Same setting as test_reinforcement.py: the paper's initial rule base; with d = TWO_RULES
rules 80 and 161 fire with mu = 0.5 each, with d = ALL_FAR only rule 242 (mu = 1).
"""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_avoid.core.reinforcement import R_FAIL, R_OK, ReinforcementLearner, RLParams
from fuzzy_avoid.core.rl_params import SHARED_RECIPE, recipe_params
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.errors import InputError

TWO_RULES = np.array([0.8, 2.2, 2.2, 2.2, 2.2])
ALL_FAR = np.array([2.2, 2.2, 2.2, 2.2, 2.2])
NEAR = np.array([2.2, 2.2, 0.35, 2.2, 2.2])  # the front group inside eq. (9)'s zone
J_A, J_B, J_FAR = 80, 161, 242


def _states(rng: np.random.Generator, n: int, steps: int) -> np.ndarray:
    return rng.uniform(0.3, 2.3, size=(steps, n, 5))


def test_the_shared_recipe_is_the_paper_plus_named_changes() -> None:
    p = recipe_params("shared")
    assert p.changed() == SHARED_RECIPE
    paper = recipe_params("paper")
    assert paper == RLParams() and paper.changed() == {}
    with pytest.raises(InputError, match="unknown RL recipe"):
        recipe_params("bogus")
    with pytest.raises(InputError, match="centres must be one of"):
        RLParams(centres="wild")  # type: ignore[arg-type]


def test_a_shared_learner_of_one_run_is_the_independent_learner() -> None:
    """Pooling one run's experience is that run's learning: same actions, same weights."""
    params = recipe_params("shared", shared=False)
    solo = ReinforcementLearner(paper_initial(), 1, params, seed=4)
    pooled = ReinforcementLearner(paper_initial(), 1, recipe_params("shared"), seed=4)
    rng = np.random.default_rng(0)
    for k, d in enumerate(_states(rng, 1, 300)):
        hit = np.array([k % 37 == 36])
        np.testing.assert_array_equal(solo.step(d, hit), pooled.step(d, hit))
    np.testing.assert_array_equal(solo.state.w, pooled.state.w)
    np.testing.assert_array_equal(solo.state.v, pooled.state.v)


def test_shared_weights_take_the_sum_of_the_actor_steps_and_the_scaled_mean_critic_step(
) -> None:
    n = 3
    inner = paper_initial()  # steering within the bounds, so no clip acts on omega here
    lr = ReinforcementLearner(inner.replace(steer=0.5 * np.asarray(inner.steer)), n,
                              recipe_params("shared"), seed=2)
    assert lr.state.w.shape == (1, 2, 243) and lr.state.v.shape == (1, 2, 243)
    assert lr.state.e.shape == (n, 2, 243)
    rng = np.random.default_rng(1)
    for d in _states(rng, n, 40):
        lr.step(d)
    e, mubar = lr.state.e.copy(), lr.state.mubar.copy()
    w, v = lr.state.w.copy(), lr.state.v.copy()
    alpha = lr.alpha()  # annealed in the recipe: the step's own
    assert alpha < lr.params.alpha
    lr.step(rng.uniform(0.3, 2.3, size=(n, 5)))
    rhat = lr.last.rhat  # type: ignore[union-attr]
    p = lr.params
    dw = (alpha * rhat[:, :, None] * e).sum(axis=0)
    dv = -(p.beta * rhat[:, :, None] * mubar[:, None, :]).mean(axis=0) * np.sqrt(n)
    np.testing.assert_allclose(lr.state.w[0], w[0] + dw, atol=1e-15)
    np.testing.assert_allclose(lr.state.v[0], v[0] + dv, atol=1e-15)
    rb = lr.rulebase(0)
    assert rb.provenance["rl_robots"] == n and rb.provenance["rl_steps"] == 41 * n
    with pytest.raises(InputError, match="one rule base"):
        lr.rulebase(1)


def test_the_noise_eligibility_is_the_spg_draw_even_where_the_action_is_clipped() -> None:
    """At speed 0 every applied speed is clipped up to 0: y' - y is never negative there,
    but the SPG's draw is, so the speed eligibility has both signs (no drift)."""
    init = paper_initial().replace(speed=np.zeros(243))
    signs = {}
    for reading in ("perturbation", "noise"):
        lr = ReinforcementLearner(init, 64, recipe_params("shared", eligibility=reading,
                                                          failure="contact"), seed=3)
        lr.step(np.tile(ALL_FAR, (64, 1)))
        last = lr.last
        assert last is not None
        inc = lr.state.e[:, 0, J_FAR] / (1 - lr.params.delta)  # mu = 1 for rule 242
        if reading == "noise":
            drawn = last.applied[:, 0] - last.y[:, 0]
            clipped = drawn == 0.0
            assert clipped.any()
            np.testing.assert_allclose(inc[~clipped], drawn[~clipped])
        signs[reading] = (inc < 0).any()
    assert not signs["perturbation"] and signs["noise"]


def test_additive_centres_move_by_the_weight_and_do_not_wind_up_at_a_bound() -> None:
    lr = ReinforcementLearner(paper_initial(), 1, recipe_params("shared"), seed=0)
    base = lr.base.copy()
    middle = 121  # NR everywhere: Table II's steering there is 0
    lr.state.w[0, 1, middle] = 0.1
    np.testing.assert_allclose(lr.centres()[0, 1, middle], base[1, middle] + 0.1)
    # steering centres stay within what the robot can turn in a step, +-30 deg
    lr.state.w[0, 1, middle] = 1.0
    assert lr.centres()[0, 1, middle] == pytest.approx(np.radians(30))
    # speed centres within [0, V_max] (the speed the robot may be given)
    lr.state.w[0, 0, J_FAR] = 10.0
    assert lr.centres()[0, 0, J_FAR] == pytest.approx(lr.params.v_max)
    lr.step(ALL_FAR)  # the step clips omega back to where its centre is
    assert lr.state.w[0, 0, J_FAR] == pytest.approx(lr.params.v_max - base[0, J_FAR])


def test_the_progress_reward_pays_for_speed_up_to_b1_and_failures_stay_minus_one() -> None:
    lr = ReinforcementLearner(paper_initial(), 3, recipe_params("shared"), seed=0)
    lr.step(np.tile(ALL_FAR, (3, 1)))
    assert lr.last is not None
    np.testing.assert_array_equal(lr.last.r, 0.0)  # nothing applied before the first step
    lr.state.last_speed[:] = [0.0, 0.075, 0.3]
    lr.step(np.tile(ALL_FAR, (3, 1)), collided=[False, False, True])
    np.testing.assert_allclose(lr.last.r, [0.0, R_OK / 2, R_FAIL])


def test_zone_entry_fails_once_and_the_robot_goes_on_in_the_zone() -> None:
    """failure="entry": the entry step is terminal (r = -1); later steps in the zone are
    ordinary ones (with eq. 9's "otherwise" reward), until the robot leaves and re-enters."""
    params = recipe_params("shared", reward="eq9", spg=False, v_init=0.0)
    lr = ReinforcementLearner(paper_initial(), 1, params, seed=0)
    seen = []
    for d in (ALL_FAR, NEAR, NEAR, NEAR, ALL_FAR, NEAR):
        failed = lr.zone_entries(d)
        lr.step(d, failed=failed)
        assert lr.last is not None
        seen.append((bool(failed[0]), float(lr.last.r[0])))
    assert seen == [(False, R_OK), (True, R_FAIL), (False, R_OK), (False, R_OK),
                    (False, R_OK), (True, R_FAIL)]
    assert int(lr.state.failures[0]) == 2
    # the paper's reading gives r = -1 for every step in the zone
    paper = ReinforcementLearner(paper_initial(), 1, RLParams(spg=False), seed=0)
    rs = []
    for d in (ALL_FAR, NEAR, NEAR):
        paper.step(d)
        rs.append(float(paper.last.r[0]))  # type: ignore[union-attr]
    assert rs == [R_OK, R_FAIL, R_FAIL]


def test_annealing_lowers_alpha_with_the_learning_steps_of_all_runs() -> None:
    lr = ReinforcementLearner(paper_initial(), 4, recipe_params("shared", anneal=100.0),
                              seed=0)
    assert lr.alpha() == pytest.approx(0.8)
    for _ in range(25):
        lr.step(np.tile(ALL_FAR, (4, 1)))
    assert lr.alpha() == pytest.approx(0.8 * 100 / 200)  # 100 learning steps done
    assert ReinforcementLearner(paper_initial(), 1).alpha() == 0.8


def test_a_shared_learner_resumes_exactly_and_old_checkpoints_without_last_speed_load(
) -> None:
    lr = ReinforcementLearner(paper_initial(), 5, recipe_params("shared"), seed=9)
    rng = np.random.default_rng(3)
    for d in _states(rng, 5, 30):
        lr.step(d)
    twin = lr.copy()
    future = _states(rng, 5, 30)
    for d in future:
        np.testing.assert_array_equal(lr.step(d), twin.step(d))
    arrays = lr.state_arrays()
    del arrays["last_speed"]
    old = ReinforcementLearner.from_state(lr.state_meta(), arrays)
    np.testing.assert_array_equal(old.state.last_speed, 0.0)
    np.testing.assert_array_equal(old.state.w, lr.state.w)
