"""sim_node's sonar artifacts over real DDS: late sonars keep their real stamps, the
readings are the library's, and bad artifact parameters end the start-up with one line."""

from __future__ import annotations

import subprocess
from typing import Any

import numpy as np
import pytest
from test_sim_node import Probe, sim_argv

from conftest import ProcessLauncher, RosHarness
from sim_node.artifacts import SonarArtifacts
from sim_node.ros.node import artifacts_from_parameters
from sim_node.sim import Simulator
from sim_node.world import load_world

pytestmark = pytest.mark.ros

FRONT = list(range(4, 11))  # sonars 5..11, 0-based


def test_late_front_sonars_carry_the_stamps_of_their_measurements(
        ros: RosHarness, procs: ProcessLauncher) -> None:
    world = load_world("lab_l4")
    node = procs.start(sim_argv(**{"world": "lab_l4", "lockstep": True, "seed": 4,
                                   "artifacts.delay": 0.9, "artifacts.delayed_sonars": "5-11",
                                   "artifacts.specular_angle": 45.0}), name="sim_node")
    probe = Probe(ros)
    ros.spin_until(lambda: len(probe.odom) >= 1, timeout=60, what="the first scan")
    commands = [(0.2, 0.1), (0.3, 0.0), (0.2, -0.2), (0.1, 0.3), (0.3, 0.0), (0.2, 0.1)]
    latest: list[dict[int, float]] = []  # per scan: the stamp of each sonar's newest message
    for linear, angular in commands:
        before, seen = max(probe.odom), len(probe.arrivals)
        probe.send(linear, angular)

        def next_scan(b: float = before, n: int = seen) -> bool:
            # the step's own scan: a new odom stamp and every on-time sonar at it (under
            # load lockstep re-publishes the waiting scan, whose 24 readings are no answer)
            if max(probe.odom) <= b:
                return False
            new = max(probe.odom)
            arrived = probe.arrivals[n:]
            on_time = {k for s, k in arrived if s == new}
            return len({k for _, k in arrived}) == 24 and \
                all(k in on_time for k in range(24) if k not in FRONT)

        ros.spin_until(next_scan, what="the next scan")
        latest.append({k: s for s, k in probe.arrivals})
    stamps = sorted(probe.odom)
    dt = 0.3
    assert np.diff(stamps) == pytest.approx([dt] * len(commands))
    # 0.9 s = 3 steps: the front sonars' newest stamps lag the scan by three steps (the
    # first scan's stamp until three steps exist); the others are current
    for t, last in enumerate(latest, start=1):
        for k in range(24):
            lag = min(t, 3) if k in FRONT else 0
            assert last[k] == pytest.approx(stamps[t - lag]), (t, k)
    # grouped by stamp, the readings are what the library measured at each step, with the
    # same specular misses
    ref = Simulator(world, artifacts=SonarArtifacts(specular_angle=45.0))
    for t, stamp in enumerate(stamps[:len(commands) - 2]):
        expected = ref.scan()
        got = np.array([probe.ranges[stamp][k].range for k in range(24)])
        assert np.array_equal(np.isinf(got), np.isinf(expected)), t
        finite = np.isfinite(got)
        np.testing.assert_allclose(got[finite], expected[finite], atol=1e-6)
        linear, angular = commands[t]
        ref.step(linear, angular * dt)
    assert node.stop() == 0
    out, err = node.output()
    assert "sonar artifacts: specular misses beyond 45 deg incidence, sonars 5-11 3 scans late" \
        in out + err
    assert "Traceback" not in out + err


@pytest.mark.parametrize("params, message", [
    ({"artifacts.delayed_sonars": "0-30"}, "parameter 'artifacts.delayed_sonars' must name "
                                           "sonars"),
    ({"artifacts.dropout": 1.5}, "parameter 'artifacts.dropout' must be in [0, 1], got 1.5"),
    ({"artifacts.specular_angle": 120.0}, "parameter 'artifacts.specular_angle' must be in "
                                          "[0, 90]"),
])
def test_bad_artifact_parameters_exit_1_with_one_line(params: dict[str, Any], message: str,
                                                      ros_domain: int) -> None:
    res = subprocess.run(sim_argv(**params), capture_output=True, text=True, timeout=60)
    assert res.returncode == 1, res
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("sim_node: error: "), res.stderr
    assert message in lines[0]


def test_the_delay_parameter_is_whole_steps() -> None:
    values = {"artifacts.specular_angle": 60.0, "artifacts.dropout": 0.05,
              "artifacts.crosstalk": 0.1, "artifacts.delay": 4.0,
              "artifacts.delayed_sonars": "5-11"}
    arts = artifacts_from_parameters(values, 0.3)
    assert arts == SonarArtifacts(specular_angle=60.0, dropout=0.05, crosstalk=0.1, delay=13,
                                  delayed=tuple(range(5, 12)))
    assert artifacts_from_parameters({**values, "artifacts.delay": 0.1}, 0.3).delay == 0
