"""Sonar artifacts in the simulators: each one's geometry or statistics, seeding, and off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.constants import ROBOT_RADIUS
from fuzzy_avoid.errors import InputError
from sim_node.artifacts import (
    MEASURED_ARTIFACTS,
    NO_ARTIFACTS,
    SonarArtifacts,
    format_sonars,
    parse_sonars,
)
from sim_node.sim import BatchSimulator, Simulator
from sim_node.world import World, load_world, parse_world

S8 = 7  # 0-based index of sonar 8, straight ahead


def wall_world(extra: str = "") -> World:
    return parse_world("bounds: [0, 0, 10, 10]\nstarts: {s: {x: 5, y: 5, theta: 0}}\n"
                       f"walls:\n  - [6.0, 0.0, 6.0, 10.0]\n{extra}", "walls.yaml")


def scan_at(world: World, theta_deg: float, artifacts: SonarArtifacts | None = None,
            x: float = 5.0) -> np.ndarray:
    return Simulator(world, start=(x, 5.0, math.radians(theta_deg)),
                     artifacts=artifacts).scan()


@pytest.mark.parametrize("incidence", [0.0, 30.0, 55.0, 59.0, 61.0, 65.0, 72.0])
def test_a_wall_met_beyond_the_critical_angle_gives_no_echo(incidence: float) -> None:
    w = wall_world()
    plain = scan_at(w, incidence, x=5.4)
    assert np.isfinite(plain[S8])  # the ideal sonar 8 sees the wall
    got = scan_at(w, incidence, SonarArtifacts(specular_angle=60.0), x=5.4)
    # every sonar whose axis meets the wall beyond 60 deg misses it (nothing else is in
    # reach: it reads +inf); the others read it as the ideal sonar does
    axes = np.radians(incidence) + np.radians(np.arange(7, -17, -1) * 15.0)
    far = np.abs(np.cos(axes)) < math.cos(math.radians(60.0))
    assert far[S8] == (incidence > 60.0)
    assert np.all(got[far] == math.inf)
    assert np.array_equal(got[~far], plain[~far])


def test_behind_a_missed_wall_the_next_echo_is_read() -> None:
    # a post beyond the wall's end, in sonar 8's cone; the wall is nearer but met at 70 deg
    th = math.radians(70.0)
    post = (5.0 + 1.6 * math.cos(th), 5.0 + 1.6 * math.sin(th))
    w = parse_world("bounds: [0, 0, 10, 10]\nstarts: {s: {x: 5, y: 5, theta: 0}}\n"
                    "walls:\n  - [5.5, 5.0, 5.5, 10.0]\n"
                    f"circles: [[{post[0]!r}, {post[1]!r}, 0.1]]\n", "post.yaml")
    plain = scan_at(w, 70.0)
    got = scan_at(w, 70.0, SonarArtifacts(specular_angle=60.0))
    sensor = (5.0 + ROBOT_RADIUS * math.cos(th), 5.0 + ROBOT_RADIUS * math.sin(th))
    to_post = math.dist(sensor, post) - 0.1
    assert plain[S8] < to_post - 0.3  # the wall first, ideally
    assert got[S8] == pytest.approx(to_post, abs=1e-9)  # the post through the missed wall


def test_discs_always_echo() -> None:
    w = parse_world("bounds: [0, 0, 20, 20]\nstarts: {s: {x: 5, y: 5, theta: 0}}\n"
                    "circles: [[6.5, 5.3, 0.3]]\n", "disc.yaml")
    for theta in (0.0, 40.0, 75.0, 170.0):
        plain = scan_at(w, theta)
        assert np.array_equal(scan_at(w, theta, SonarArtifacts(specular_angle=5.0)), plain)


def test_dropouts_lose_readings_at_the_given_rate() -> None:
    w = load_world("rooms")
    plain, lossy = Simulator(w, seed=3), Simulator(w, seed=3,
                                                   artifacts=SonarArtifacts(dropout=0.2))
    lost = seen = 0
    for _ in range(300):
        a, b = plain.scan(), lossy.scan()
        same = a == b
        assert np.all(same | (b == math.inf))  # a dropout reads +inf, nothing else changes
        echo = np.isfinite(a)
        lost += int(np.count_nonzero(echo & ~same))
        seen += int(np.count_nonzero(echo))
        plain.step(0.2, 0.1)
        lossy.step(0.2, 0.1)
    assert seen > 1000
    assert lost / seen == pytest.approx(0.2, abs=0.04)  # binomial: sd ~0.01


def test_crosstalk_reads_a_neighbours_earlier_echo() -> None:
    # sonar 8 faces open space; its neighbours 7 and 9 see the wall (nearer than l_max)
    w = parse_world("bounds: [0, 0, 30, 30]\nstarts: {s: {x: 5, y: 5, theta: 0}}\n"
                    "walls:\n  - [5.6, 5.06, 5.6, 9.0]\n  - [5.6, 4.94, 5.6, 1.0]\n",
                    "gap.yaml")
    sim = Simulator(w, start=(5.0, 5.0, 0.0), seed=11, artifacts=SonarArtifacts(crosstalk=0.3))
    ideal = Simulator(w, start=(5.0, 5.0, 0.0)).scan()
    assert ideal[S8] == math.inf and np.isfinite(ideal[S8 - 1]) and np.isfinite(ideal[S8 + 1])
    got = np.array([sim.scan() for _ in range(2000)])
    # each reading is its own or the earlier of it and one neighbour's
    left, right = np.roll(ideal, 1), np.roll(ideal, -1)
    allowed = (got == ideal) | (got == np.minimum(ideal, left)) | (got == np.minimum(ideal, right))
    assert np.all(allowed)
    heard = np.mean(got[:, S8] != math.inf)
    assert heard == pytest.approx(0.3, abs=0.04)  # either neighbour's echo is earlier
    assert set(np.unique(got[:, S8])) <= {math.inf, ideal[S8 - 1], ideal[S8 + 1]}


def test_late_delivery_keeps_the_measured_readings_and_says_their_age() -> None:
    w = load_world("rooms")
    late = SonarArtifacts(delay=3, delayed=parse_sonars("5-11"))
    sim, ref = Simulator(w, artifacts=late), Simulator(w)
    measured, delivered, ages = [], [], []
    for _ in range(8):
        measured.append(ref.scan())
        delivered.append(sim.scan())
        ages.append(sim.scan_age)
        for s in (sim, ref):
            s.step(0.3, 0.05)
    front = np.zeros(24, dtype=bool)
    front[4:11] = True
    for t, (d, age) in enumerate(zip(delivered, ages, strict=True)):
        lag = min(t, 3)  # before three scans exist, the first one is the oldest
        assert np.array_equal(age, np.where(front, lag, 0))
        assert np.array_equal(d[~front], measured[t][~front])
        assert np.array_equal(d[front], measured[t - lag][front])
    assert not np.array_equal(measured[0][front], measured[5][front])  # it did move


def test_one_robot_and_a_batch_of_one_draw_the_same_artifacts() -> None:
    w = load_world("rooms")
    arts = SonarArtifacts(specular_angle=50.0, dropout=0.1, crosstalk=0.2, delay=2,
                          delayed=(8, 9))
    one = Simulator(w, seed=42, noise=0.1, artifacts=arts)
    batch = BatchSimulator(w, 1, seed=42, noise=0.1, starts=tuple(one.pose), artifacts=arts)
    rng = np.random.default_rng(0)
    for _ in range(60):
        a, b = one.scan(), batch.scan()[0]
        assert np.array_equal(np.isinf(a), np.isinf(b))
        np.testing.assert_allclose(a[np.isfinite(a)], b[np.isfinite(b)], rtol=0, atol=1e-9)
        assert np.array_equal(one.scan_age, batch.scan_age)
        v, s = rng.uniform(0.0, 0.4), rng.uniform(-0.3, 0.3)
        one.step(v, s)
        batch.step(v, s)


def test_artifacts_leave_the_noise_as_it_was() -> None:
    w = load_world("rooms")
    plain = Simulator(w, seed=5, noise=0.3)
    # specular misses only change which obstacle is nearest; dropouts only add +inf
    arts = Simulator(w, seed=5, noise=0.3, artifacts=SonarArtifacts(dropout=0.5))
    for _ in range(50):
        a, b = plain.scan(), arts.scan()
        kept = b != math.inf
        assert np.array_equal(a[kept], b[kept])


def test_off_by_default_and_bit_for_bit() -> None:
    w = load_world("rooms")
    assert not NO_ARTIFACTS.active and NO_ARTIFACTS.describe() == "no sonar artifacts"
    a, b = Simulator(w, seed=1, noise=0.2), Simulator(w, seed=1, noise=0.2,
                                                      artifacts=SonarArtifacts())
    ba = BatchSimulator(w, 3, seed=1, noise=0.2)
    bb = BatchSimulator(w, 3, seed=1, noise=0.2, artifacts=NO_ARTIFACTS)
    for _ in range(30):
        assert a.scan().tobytes() == b.scan().tobytes()
        assert ba.scan().tobytes() == bb.scan().tobytes()
        assert not a.scan_age.any() and not ba.scan_age.any()
        for s in (a, b):
            s.step(0.3, 0.1)
        for s in (ba, bb):
            s.step(0.3, 0.1)


def test_the_measured_set_and_its_description() -> None:
    assert MEASURED_ARTIFACTS.specular_angle == 60.0
    assert MEASURED_ARTIFACTS.dropout == 0.05 and MEASURED_ARTIFACTS.crosstalk > 0
    assert MEASURED_ARTIFACTS.describe() == (
        "specular misses beyond 60 deg incidence, 5 % dropouts, 5 % crosstalk")
    late = SonarArtifacts(delay=4, delayed=(5, 6, 7, 19))
    assert late.describe() == "sonars 5-7,19 4 scans late"
    assert late.as_dict()["delayed"] == [5, 6, 7, 19]


@pytest.mark.parametrize("kwargs, message", [
    ({"specular_angle": 95.0}, "specular_angle must be a number in [0, 90]"),
    ({"dropout": -0.1}, "dropout must be a number in [0, 1]"),
    ({"crosstalk": math.nan}, "crosstalk must be a number"),
    ({"delay": 1.5}, "delay must be a whole number of scans"),
    ({"delay": 2, "delayed": (0, 3)}, "delayed must name distinct sonars 1..24"),
    ({"delay": 2, "delayed": (3, 3)}, "delayed must name distinct sonars"),
])
def test_bad_settings_are_named(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        SonarArtifacts(**kwargs)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="artifacts must be a SonarArtifacts"):
        Simulator(load_world("rooms"), artifacts={"dropout": 0.1})  # type: ignore[arg-type]


def test_sonar_lists() -> None:
    assert parse_sonars("") == ()
    assert parse_sonars("5-11") == tuple(range(5, 12))
    assert parse_sonars(" 3, 7-9 ,24") == (3, 7, 8, 9, 24)
    assert format_sonars(parse_sonars("3,7-9,24")) == "3,7-9,24"
    for bad, message in [("0-3", "not within 1..24"), ("9-5", "not within"),
                         ("x", "not a number"), ("4,4", "names a sonar twice")]:
        with pytest.raises(InputError, match=message):
            parse_sonars(bad)
