"""Issue 20, any rule base behind the guard, over real DDS: sim_node in lockstep (as the
shipped ``demo_navigate.launch.py`` runs it) and the avoidance node with a weakly trained, a
full-speed-ahead, a full-turn and a random rule base, with and without ``use_sim_time``:
zero contacts.

The weak rule base is made as the issue made it: 300 pairs of a shipped bag (supervised),
then 300 reinforcement-learning steps.  The batch simulator runs the same property over
thousands of runs (test/experiments/test_adversarial.py, bench/bench_any_rulebase.py).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from support.fault_rig import Watch, start_sim

from conftest import REPO, ProcessLauncher, RosHarness
from fuzzy_avoid.core.constants import Y2_MAX
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: The goal the demo's navigation stage sends in course_9.
GOAL = (9.4, 3.5)


@pytest.fixture(scope="module")
def rule_bases(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    out = tmp_path_factory.mktemp("rule_bases")
    fa = [sys.executable, "-m", "fuzzy_avoid"]
    sl, weak = out / "weak_sl.json", out / "weak.json"
    subprocess.run([*fa, "train-sl", "-o", str(sl), "--max-samples", "300", "--quiet",
                    str(REPO / "bags" / "rooms_demo_a")], check=True, capture_output=True)
    subprocess.run([*fa, "train-rl", "--recipe", "paper", "--init", str(sl), "--steps", "300",
                    "-o", str(weak), "--quiet"], check=True, capture_output=True)
    base = load_rulebase("paper-initial")
    rng = np.random.default_rng(20)
    made = {"straight": base.replace(speed=np.full(243, 0.5), steer=np.zeros(243)),
            "turn": base.replace(speed=np.full(243, 0.5), steer=np.full(243, Y2_MAX)),
            "random": base.replace(speed=rng.uniform(0.0, 0.5, 243),
                                   steer=rng.uniform(-Y2_MAX, Y2_MAX, 243))}
    paths = {"weak": str(weak)}
    for name, rb in made.items():
        save_rulebase(rb, out / f"{name}.json")
        paths[name] = str(out / f"{name}.json")
    return paths


@pytest.mark.parametrize(("name", "sim_time", "steps"), [
    ("weak", False, 1006),  # the row: demo_navigate as shipped then
    ("weak", True, 500),
    ("straight", False, 500),
    ("straight", True, 500),
    ("turn", True, 300),
    ("random", False, 500),
])
def test_any_rule_base_in_lockstep_makes_no_contact(
        ros: RosHarness, procs: ProcessLauncher, avoidance_nodes: Callable[..., Any],
        rule_bases: dict[str, str], name: str, sim_time: bool, steps: int) -> None:
    """course_9 in lockstep, a goal as the demo sends it; the weak rule base used to make
    52 contacts in 1006 steps there (lockstep on, use_sim_time false)."""
    from geometry_msgs.msg import PoseStamped

    from fuzzy_avoid.ros.qos import POSE_QOS

    watch = Watch(ros)
    node = avoidance_nodes(rule_base=rule_bases[name], use_sim_time=sim_time)
    goals = ros.node("goal_sender").create_publisher(PoseStamped, "goal_pose", POSE_QOS)
    start_sim(procs, "course_9", lockstep=True, use_sim_time=sim_time)
    ros.spin_until(lambda: goals.get_subscription_count() > 0, timeout=60,
                   what="the node's goal subscription")
    goal = PoseStamped()
    goal.header.frame_id = "map"
    goal.pose.position.x, goal.pose.position.y = GOAL
    goal.pose.orientation.w = 1.0
    goals.publish(goal)
    watch.run_steps(steps)
    assert watch.collisions == 0, (name, watch.collisions, watch.steps)
    assert node.decisions > 0.5 * steps
