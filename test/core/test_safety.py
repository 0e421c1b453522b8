"""The safety layer (fuzzy_avoid.core.safety): its contract on single scans and in the simulator."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from support.scans import FREE, scan

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, Y2_MAX
from fuzzy_avoid.core.decision import DecisionStep, FuzzyController
from fuzzy_avoid.core.safety import (
    GUARD_OFF,
    GUARD_ON,
    Guard,
    GuardConfig,
    Rule,
    SafetyLayer,
    SafetyParams,
    contact_distance,
)
from fuzzy_avoid.core.sensing import SONAR_ANGLES
from fuzzy_avoid.core.sonar_filter import FilterParams
from fuzzy_avoid.errors import InputError
from fuzzy_avoid.experiments.evaluation import run_navigation
from fuzzy_avoid.files.rulebase_json import load_rulebase


def node_step(rule_base: str = "default") -> DecisionStep:
    """The avoidance node's decision step as shipped: guard on, a rule base, N = 1."""
    return DecisionStep(FuzzyController(load_rulebase(rule_base), single=True), 1,
                        guard=GUARD_ON)


def node_command(ranges: np.ndarray, rule_base: str = "default") -> tuple[float, float]:
    """What the avoidance node's step gives for one fresh scan."""
    d = node_step(rule_base).decide(ranges).decision[0]
    return d.speed, d.steer


@pytest.mark.parametrize("blocked", [-np.inf, np.nan, 0.0, -1.0])
def test_blocked_front_stops_and_turns(blocked: float) -> None:
    v, s = node_command(scan(s07=blocked, s08=blocked, s09=blocked))
    assert v <= 0.0
    assert abs(s) > math.radians(5)  # a real turn in place, not a twitch
    assert abs(s) <= Y2_MAX + 1e-12


@pytest.mark.parametrize("blocked", [-np.inf, np.nan, 0.0])
def test_a_front_that_stays_blocked_never_lets_the_robot_forward(blocked: float) -> None:
    """Rule 5: the same scan again and again (a robot whose wheels slip, a driver that
    repeats itself) -- the filter carries echoes with the commanded turn and leaves NaN
    out, so without the rule the neighbours' free readings fill the front in."""
    step_ = node_step()
    raw = np.full(24, 2.3)
    raw[6:9] = blocked
    for step in range(12):
        d = step_.decide(raw).decision[0]
        assert d.speed <= 0.0, (step, d.speed)
        assert abs(d.steer) > math.radians(5), step
        assert d.turning and d.rule in (Rule.TURN_IN_PLACE, Rule.BLIND_FRONT)
        assert {7, 8, 9} & set(d.sonars), d.sonars
        # rule 5 names the sensor from the third scan on: it cannot see, whatever the filter
        assert (d.rule is Rule.BLIND_FRONT) == (step >= 2 or np.isnan(blocked)), (step, d.rule)


def test_blocked_front_turns_toward_the_freer_side() -> None:
    near_left = {f"s{k:02d}": 0.4 for k in range(1, 7)}  # s01..s06: +105 .. +30 deg
    near_right = {f"s{k:02d}": 0.4 for k in range(10, 16)}  # s10..s15: -30 .. -105 deg
    front = {"s07": -np.inf, "s08": -np.inf, "s09": -np.inf}
    v, s = node_command(scan(**front, **near_left))
    assert v <= 0 and s < 0  # right is free: turn right (CW)
    v, s = node_command(scan(**front, **near_right))
    assert v <= 0 and s > 0


def test_all_blocked_or_unusable_means_zero_speed() -> None:
    assert node_command(np.full(24, -np.inf))[0] == 0.0
    assert node_command(np.full(24, np.nan))[0] == 0.0
    mixed = np.where(np.arange(24) % 2 == 0, -np.inf, np.nan)
    assert node_command(mixed)[0] == 0.0


def test_wall_close_ahead_caps_the_speed() -> None:
    v, s = node_command(scan(s06=0.12, s07=0.12, s08=0.12, s09=0.12, s10=0.12))
    assert 0.0 <= v <= 0.10
    assert abs(s) <= Y2_MAX


def test_free_surroundings_pass_the_command_through() -> None:
    layer = SafetyLayer(1)
    cmd = layer.apply(FREE, [0.2], [0.1])[0]
    assert cmd.speed == 0.2 and cmd.steer == 0.1
    assert cmd.rule is Rule.PASS and not cmd.intervened and not cmd.turning
    assert cmd.limit == math.inf and cmd.sonars == ()


def _dense_arcs(ranges: np.ndarray) -> np.ndarray:
    """Echo points of one scan, independently of the module: 61 samples per 15 deg cone,
    blocked and unusable readings on the rim at the sensor."""
    pts = []
    for k, reading in enumerate(ranges):
        if reading == np.inf:
            continue
        dist = 0.0 if not (reading >= L_MIN) else min(float(reading), L_MAX)
        for a in np.linspace(-7.5, 7.5, 61):
            u = SONAR_ANGLES[k] + math.radians(a)
            pts.append((ROBOT_RADIUS * math.cos(SONAR_ANGLES[k]) + dist * math.cos(u),
                        ROBOT_RADIUS * math.sin(SONAR_ANGLES[k]) + dist * math.sin(u)))
    return np.asarray(pts).reshape(-1, 2)


def _sweep_clearance(points: np.ndarray, heading: float, length: float) -> float:
    """Smallest distance from the centre's straight sweep (0 .. length along heading) to
    any point ahead of the start (points behind the centre line move away)."""
    if len(points) == 0:
        return math.inf
    e = np.array([math.cos(heading), math.sin(heading)])
    along = points @ e
    ahead = along > 0
    if not ahead.any():
        return math.inf
    t = np.clip(along[ahead], 0.0, length)
    foot = t[:, None] * e[None, :]
    return float(np.hypot(*(points[ahead] - foot).T).min())


def test_time_to_contact_on_random_scans() -> None:
    """For random scans and requests, the commanded move continued for T + tau never
    brings the disc onto an echo arc (checked with a denser arc than the module's)."""
    rng = np.random.default_rng(12)
    params = SafetyParams()
    delay = FilterParams().delay
    horizon = params.time_to_contact + delay
    for _ in range(300):
        kind = rng.random(24)
        ranges = np.where(kind < 0.55, rng.uniform(0.1, 2.1, 24),
                          np.where(kind < 0.85, np.inf, np.where(kind < 0.95, -np.inf, np.nan)))
        layer = SafetyLayer(1, params, delay)
        v_req, s_req = rng.uniform(0.0, 0.5), rng.uniform(-1.0, 1.0)
        cmd = layer.apply(ranges, [v_req], [s_req])[0]
        v, s = cmd.speed, cmd.steer
        assert abs(s) <= Y2_MAX + 1e-12
        assert 0.0 <= v <= v_req + 1e-12
        # the decision says what happened, without comparing floats
        assert cmd.intervened == (cmd.rule is not Rule.PASS)
        if cmd.rule is Rule.PASS:
            assert (v, s) == (v_req, s_req)
        if cmd.rule in (Rule.TIME_TO_CONTACT, Rule.BLIND_FRONT) and not cmd.turning:
            assert v == pytest.approx(cmd.limit, abs=1e-15) and cmd.limit < v_req
            assert cmd.sonars
        if v > 0:
            clear = _sweep_clearance(_dense_arcs(ranges), s, v * horizon)
            # the module samples 7 points per arc: allow the chord error of that sampling
            assert clear >= ROBOT_RADIUS - 0.005, (ranges, v, s, clear)


def test_contact_distance_head_on_and_beside() -> None:
    wall = scan(s08=0.5)
    assert contact_distance(wall[None], np.zeros(1), ROBOT_RADIUS)[0] == pytest.approx(
        0.5, abs=0.01)
    # 90 deg to the side, the same echo is not in the way of a forward move
    assert contact_distance(scan(s02=0.05)[None], np.zeros(1), ROBOT_RADIUS)[0] == np.inf
    # a blocked sensor ahead of the centre line blocks at once
    assert contact_distance(scan(s04=-np.inf)[None], np.zeros(1), ROBOT_RADIUS)[0] == 0.0


@pytest.mark.parametrize("steer", [5.0, -5.0, np.nan, np.inf])
def test_steering_stays_within_the_turn_limit(steer: float) -> None:
    layer = SafetyLayer(3)
    scans = np.stack([FREE, scan(s08=-np.inf), scan(s05=0.3, s06=0.3)])
    for _ in range(5):
        cmd = layer.apply(scans, [0.3, 0.3, 0.3], [steer] * 3)
        assert np.all(np.abs(cmd.steer) <= Y2_MAX + 1e-12)
        assert np.all(np.isfinite(cmd.speed)) and np.all(np.isfinite(cmd.steer))
        assert cmd.intervened.all()  # clipped, turned or made finite: never a silent pass


def test_turn_side_is_committed_until_the_front_is_free() -> None:
    """A symmetric dead end straight ahead: the layer picks a side once and keeps it, even
    when the requested steering keeps changing sides."""
    layer = SafetyLayer(1)
    blocked = scan(s05=0.15, s06=-np.inf, s07=-np.inf, s08=-np.inf, s09=-np.inf,
                   s10=-np.inf, s11=0.15)
    sides = []
    for k in range(6):
        cmd = layer.apply(blocked, [0.2], [0.3 if k % 2 else -0.3])[0]
        assert cmd.speed == 0.0 and cmd.turning and cmd.rule is Rule.TURN_IN_PLACE
        assert set(cmd.sonars) <= set(range(5, 12)) and 8 in cmd.sonars
        sides.append(np.sign(cmd.steer))
    assert len(set(sides)) == 1
    cmd = layer.apply(FREE, [0.2], [0.0])[0]
    assert not cmd.turning and cmd.speed == pytest.approx(0.2)
    layer.reset()
    assert not layer.turning[0]


def test_guard_off_is_the_identity() -> None:
    g = GUARD_OFF.make(2)
    raw = np.stack([scan(s08=-np.inf), scan(s01=0.5)])
    assert np.array_equal(g.sense(raw), raw, equal_nan=True)
    d = g.limit([0.3, 0.1], [1.0, -0.2])
    assert d.speed.tolist() == [0.3, 0.1] and d.steer.tolist() == [1.0, -0.2]
    assert d.rules == (Rule.PASS, Rule.PASS)
    assert not GUARD_OFF.enabled and GUARD_ON.enabled
    assert GuardConfig(safety=None).describe().startswith("sonar filter")


def test_guard_keep_and_reset_follow_the_robots() -> None:
    g = Guard.default(3)
    blocked = scan(s07=-np.inf, s08=-np.inf, s09=-np.inf)
    scans = np.stack([FREE, blocked, FREE])
    for _ in range(3):  # (free space confirmed)
        g.sense(scans)
        v = g.limit([0.2, 0.2, 0.2], [0.0, 0.0, 0.0]).speed
    assert v[1] == 0.0 and v[0] > 0 and v[2] > 0
    g.keep([1, 2])
    assert g.n == 2 and g.safety is not None and g.safety.turning.tolist() == [True, False]
    g.reset([0])
    assert g.safety.turning.tolist() == [False, False]
    with pytest.raises(InputError):
        g.keep([5])


DEAD_END = """
name: dead_end
bounds: [0, 0, 8, 6]
walls:
  - [[2.0, 2.4], [4.0, 2.4], [4.0, 3.4], [2.0, 3.4]]
starts: {inside: {x: 3.2, y: 2.9, theta_deg: 0}}
"""


class Straight:
    """A controller that always asks for straight ahead at 0.2 m/s."""

    name = "straight"

    def act(self, ranges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = len(ranges)
        return np.full(n, 0.2), np.zeros(n)


@pytest.mark.parametrize("ctrl", ["straight", "default"])
def test_no_deadlock_in_a_dead_end(tmp_path: Path, ctrl: str) -> None:
    """Started deep in a 1 m wide dead end facing its closed end, the guarded robot turns
    round and drives out -- never touching a wall -- even with a controller that only
    ever asks for straight ahead."""
    from sim_node.world import load_world

    path = tmp_path / "dead_end.yaml"
    path.write_text(DEAD_END)
    world = load_world(path)
    c = Straight() if ctrl == "straight" else FuzzyController(load_rulebase("default"),
                                                              "default")
    res = run_navigation(world, c, start="inside", goal=None, max_steps=200,
                         guard=GUARD_ON, record=True, runs=3, noise=0.1, seed=3)
    assert not res.collided.any()
    for traj in res.trajectories:
        assert traj[:, 0].min() < 1.9  # left the dead end through its opening (x = 2)
    plain = run_navigation(world, Straight(), start="inside", goal=None, max_steps=200,
                           guard=GUARD_OFF)
    assert plain.collided.all()  # without the layer the same controller hits the end wall


def test_bridges_close_narrow_gaps_between_adjacent_echoes() -> None:
    from fuzzy_avoid.core.free_path import BRIDGE_SAMPLES, bridge_points

    pts = bridge_points(scan(s07=0.3, s08=0.3)[None], 0.44)
    ok = ~np.isnan(pts[0])
    assert ok.sum() == BRIDGE_SAMPLES  # the one pair s07/s08
    # the bridge lies across the blind strip at +7.5 deg, about 0.3 m out from the rim
    b = pts[0][ok]
    assert np.all(np.abs(np.angle(b) - math.radians(7.5)) < math.radians(4))
    assert np.all(np.abs(np.abs(b) - (ROBOT_RADIUS + 0.3)) < 0.02)
    # a wide gap (far and near echo) is left open: the robot might pass there
    assert np.isnan(bridge_points(scan(s07=0.3, s08=1.5)[None], 0.44)).all()
    assert np.isnan(bridge_points(scan(s07=-np.inf, s08=0.3)[None], 0.44)).all()


def test_danger_limits_the_very_next_command_and_a_turn_waits_for_confirmation() -> None:
    """A near echo slows the robot from the scan it is first read in (the near view); the
    turn in place waits until the majority of the window confirms it, or until the near
    view has kept the front blocked for blocked_scans steps."""
    g = Guard.default(1)
    far = scan(s08=1.8)
    for _ in range(9):
        g.sense(far)
        g.limit([0.2], [0.0])
    near = scan(s06=0.12, s07=0.12, s08=0.12, s09=0.12, s10=0.12)
    decisions = []
    for _ in range(6):
        g.sense(near, motion=np.zeros(3))
        decisions.append(g.limit([0.2], [0.0])[0])
    first = decisions[0]
    assert first.speed <= 0.06 and not first.turning  # slowed at once, not steered
    assert first.rule is Rule.TIME_TO_CONTACT and first.limit == first.speed
    assert set(first.sonars) <= {5, 6, 7, 8, 9, 10, 11} and 8 in first.sonars
    assert all(d.speed <= 0.06 for d in decisions)


def test_an_echo_that_appears_at_the_rim_stops_the_next_command() -> None:
    """Issue 20: an obstacle appearing 5 cm ahead (-inf) used to pass for two more scans
    (the fast view needed two of three); now the next command does not move forward."""
    step = node_step()
    for _ in range(12):
        d = step.decide(FREE).decision[0]
    assert d.speed > 0.1
    for k in range(8):
        d = step.decide(scan(s07=-np.inf, s08=-np.inf, s09=-np.inf)).decision[0]
        assert d.speed <= 0.0, (k, d)


@pytest.mark.parametrize("rule_base", ["straight", "default"])
def test_a_front_that_flaps_between_blocked_and_free_never_opens(rule_base: str) -> None:
    """Issue 20: s05-s11 alternate -inf / +inf every scan behind a rule base that says full
    speed ahead -- it used to go forward on every +inf scan.  Danger needs no
    confirmation, only free space does: never forward, and it turns."""
    rb = load_rulebase("default")
    if rule_base == "straight":
        rb = rb.replace(speed=np.full(243, 0.5), steer=np.zeros(243))
    step = DecisionStep(FuzzyController(rb, single=True), 1, guard=GUARD_ON)
    for _ in range(12):
        step.decide(FREE)
    flap = {f"s{k:02d}": -np.inf for k in range(5, 12)}
    turned = 0.0
    for k in range(40):
        d = step.decide(scan(**flap) if k % 2 == 0 else FREE).decision[0]
        assert d.speed <= 0.0, (k, d)
        turned += d.steer
    assert abs(turned) > math.radians(90)


def test_free_space_is_confirmed_after_a_start_or_a_reset() -> None:
    """The scans before the start (or a reset) count as not clear: for clear_scans scans
    the robot does not move (confirming), though a turn in place may go on."""
    step = node_step()
    blocked = scan(s07=-np.inf, s08=-np.inf, s09=-np.inf)
    for stamp in range(2):
        d = step.decide(np.stack([FREE])).decision[0]
        assert d.rule is Rule.CONFIRMING and d.speed == 0.0 and d.intervened, stamp
    assert step.decide(FREE).decision[0].rule is Rule.PASS
    step.reset()
    d = step.decide(blocked).decision[0]
    assert d.turning and d.speed == 0.0 and abs(d.steer) > 0 and d.rule is Rule.TURN_IN_PLACE
    assert step.decide(FREE).decision[0].speed == 0.0  # still confirming


def test_unusable_sonars_count_as_blocked_and_none_left_stops() -> None:
    """Sonars the caller says are unusable (stale, stamped in the future, two publishers):
    a blind front is a blocked front; with none left the robot stops (stale_data)."""
    front = np.zeros(24, dtype=bool)
    front[4:11] = True
    step = node_step()
    for _ in range(5):
        d = step.decide(FREE, unusable=front[None]).decision[0]
        assert d.speed <= 0.0 and d.turning and d.rule is Rule.BLIND_FRONT
        assert set(d.sonars) & set(range(5, 12))
    rear = np.zeros(24, dtype=bool)
    rear[16:22] = True
    step = node_step()
    for _ in range(5):
        d = step.decide(FREE, unusable=rear[None]).decision[0]
    assert d.speed > 0.1 and d.rule is Rule.PASS  # what cannot be seen behind does not block
    for guard in (GUARD_ON, GUARD_OFF):
        step = DecisionStep(FuzzyController(load_rulebase("default")), 2, guard=guard)
        every = np.zeros((2, 24), dtype=bool)
        every[0] = True
        d = step.decide(np.stack([FREE, FREE]), unusable=every).decision
        assert d[0].rule is Rule.STALE_DATA and (d[0].speed, d[0].steer) == (0.0, 0.0)
        assert d[0].sonars == tuple(range(1, 25)) and d[0].intervened
        assert d[1].rule is not Rule.STALE_DATA


def test_release_does_not_hand_the_robot_back_toward_the_obstacle() -> None:
    """The step a turn ends, the controller asking to steer straight back toward what the
    robot escaped from is held (no steering back); otherwise the robot would stand still
    and turn back and forth between the two sides for ever."""
    layer = SafetyLayer(1, SafetyParams(memory_steps=0))  # the turn logic alone
    blocked = scan(s02=-np.inf, s03=0.15, s04=0.15, s05=0.15, s06=0.15, s07=-np.inf,
                   s08=-np.inf, s09=-np.inf)
    cmd = layer.apply(blocked, [0.15], [0.5])[0]
    assert cmd.turning and cmd.steer < 0  # left is blocked: it turns right
    # straight ahead is free now, but something touches the left side (s02, at 90 deg):
    # any move to the left would bring the rim onto it
    after = scan(s02=-np.inf, s08=1.5)
    cmd = layer.apply(after, [0.15], [0.5])[0]  # the controller wants to go back left
    assert not cmd.turning
    assert cmd.steer == 0.0 and cmd.speed > 0.05
    assert cmd.rule is Rule.NO_STEER_BACK and cmd.requested_steer == 0.5


# -- the decision as a value ----------------------------------------------------------------


def test_no_data_names_every_unusable_sonar_and_stops() -> None:
    layer = SafetyLayer(2)
    d = layer.apply(np.stack([np.full(24, np.nan), np.full(24, -np.inf)]), [0.2, 0.2],
                    [0.3, -0.3])
    assert d.rules == (Rule.NO_DATA, Rule.NO_DATA)
    assert d.speed.tolist() == [0.0, 0.0] and d.steer.tolist() == [0.0, 0.0]
    assert d.sonars.all() and d[0].sonars == tuple(range(1, 25))


def test_turn_clip_and_invalid_commands_are_named() -> None:
    layer = SafetyLayer(3)
    d = layer.apply(np.stack([FREE, FREE, FREE]), [0.1, np.nan, 0.1], [1.0, 0.0, np.nan])
    assert d.rules == (Rule.TURN_CLIP, Rule.INVALID_COMMAND, Rule.INVALID_COMMAND)
    assert d.steer[0] == Y2_MAX and d.speed[1] == 0.0 and d.steer[2] == 0.0
    assert np.isnan(d.requested_speed[1]) and d.requested_steer[0] == 1.0
    assert d.intervened.all() and not d.sonars.any()


def test_a_hold_stops_without_a_turn_and_is_no_intervention() -> None:
    """The caller's stop (navigation: at the goal, no pose) wins over a turn in place."""
    g = Guard.default(2)
    blocked = scan(s07=-np.inf, s08=-np.inf, s09=-np.inf)
    g.sense(np.stack([blocked, blocked]))
    d = g.limit([0.0, 0.2], [0.0, 0.0], hold=[True, False])
    assert d[0].rule is Rule.NAVIGATION_STOP and (d[0].speed, d[0].steer) == (0.0, 0.0)
    assert not d[0].turning and not d[0].intervened and d[0].sonars == ()
    assert d[1].rule is Rule.TURN_IN_PLACE and d[1].turning and d[1].intervened
    # the guard takes the stop as the robot's motion, not the turn it would have made
    assert g._last_speed[0] == 0.0 and g._last_steer[0] == 0.0


def test_the_time_to_contact_limit_names_the_sonars_in_the_path() -> None:
    """A wall 0.3 m ahead limits a 0.4 m/s request; the limit and its sonars are given,
    and echoes beside the path (s02, s14) are not among them."""
    layer = SafetyLayer(1)
    ranges = scan(s07=0.3, s08=0.3, s09=0.3, s02=0.3, s14=0.3)
    d = layer.apply(ranges, [0.4], [0.0])[0]
    assert d.rule is Rule.TIME_TO_CONTACT
    expected = (contact_distance(ranges[None], np.zeros(1), SafetyParams().radius)[0]
                - 0.05) / 1.0
    assert d.limit == pytest.approx(expected, abs=0.02) and d.speed == d.limit
    assert 8 in d.sonars and not {2, 14} & set(d.sonars)
    assert layer.apply(ranges, [0.01], [0.0])[0].rule is Rule.PASS  # slow enough: untouched


def test_decisions_are_not_iterable_into_commands() -> None:
    g = Guard.default(2)
    g.sense(np.stack([FREE, FREE]))
    with pytest.raises(TypeError):
        _v, _s = g.limit([0.1, 0.1], [0.0, 0.0])  # type: ignore[misc]


def test_limit_without_a_sensed_scan_is_an_input_error() -> None:
    with pytest.raises(InputError, match="sense"):
        Guard.default(1).limit([0.1], [0.0])


@pytest.mark.parametrize(("field", "value"), [
    ("time_to_contact", 0.0), ("stop_distance", -0.1), ("memory_steps", -1),
    ("commit_steps", 1.5), ("max_steer", 1.0), ("creep_speed", math.nan), ("blocked_scans", True),
])
def test_bad_safety_parameters_are_the_packages_errors(field: str, value: object) -> None:
    with pytest.raises(InputError, match=field):
        SafetyParams(**{field: value})  # type: ignore[arg-type]
    with pytest.raises(InputError, match="turn_step"):
        SafetyParams(turn_step=0.5, max_steer=0.4)


def test_one_robot_and_a_batch_decide_alike_to_the_last_bit() -> None:
    """A few robots weigh full rings, a batch only the arcs within reach: the same
    decisions, bit for bit, over a random walk of scans (filter, memory, turns)."""
    rng = np.random.default_rng(21)
    n = 12
    batch = Guard.default(n)
    ones = [Guard.default(1) for _ in range(n)]
    for _ in range(40):
        kind = rng.random((n, 24))
        raw = np.where(kind < 0.6, rng.uniform(0.05, 1.2, (n, 24)),
                       np.where(kind < 0.85, np.inf, np.where(kind < 0.95, -np.inf, np.nan)))
        v, s = rng.uniform(-0.1, 0.5, n), rng.uniform(-0.6, 0.6, n)
        batch.sense(raw)
        b = batch.limit(v, s)
        for i, g in enumerate(ones):
            g.sense(raw[i:i + 1])
            o = g.limit(v[i:i + 1], s[i:i + 1])
            for name in ("speed", "steer", "rule", "limit", "sonars", "turning"):
                assert np.array_equal(getattr(b, name)[i], getattr(o, name)[0]), (name, i)
