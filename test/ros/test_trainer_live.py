"""Live demonstrations over DDS: the scripted demonstrator (teleop) drives sim_node through
cmd_vel -- Twist, or TwistStamped as Jazzy's teleop_twist_keyboard sends it -- while the
trainer learns from it on-line and records what it learned from; `fuzzy-avoid train-sl` on
that bag then learns the very same rule base."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ProcessLauncher, exe

pytestmark = pytest.mark.ros

COMMANDS = 250


def _wait(proc: object, what: str, condition: object, timeout: float) -> None:
    end = time.monotonic() + timeout
    while not condition():  # type: ignore[operator]
        if time.monotonic() > end:
            pytest.fail(f"timed out waiting for {what}: {proc.output()[1][-3000:]}")  # type: ignore[attr-defined]
        time.sleep(0.1)


@pytest.mark.parametrize("stamped", [False, True], ids=["twist", "twist_stamped"])
def test_a_live_session_learns_what_train_sl_learns_from_its_bag(
        ros_domain: int, procs: ProcessLauncher, tmp_path: Path, stamped: bool) -> None:
    from fuzzy_avoid.bag.reader import iter_bag_messages
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    flag = "true" if stamped else "false"
    out = tmp_path / "live.json"
    record = tmp_path / "demos"
    trainer = procs.start([*exe("trainer"), "--ros-args", "-p", "demonstrations:=live",
                           "-p", "target:=robot", "-p", f"output:={out}", "-p",
                           f"record:={record}", "-p", "init:=paper-initial", "-p",
                           "log_every:=100", "-p", f"stamped:={flag}"], name="trainer")
    _wait(trainer, "the trainer", lambda: "waiting for scans" in trainer.output()[1], 60)
    teleop = procs.start([*exe("teleop"), "--ros-args", "-p", "source:=demonstrator", "-p",
                          f"max_steps:={COMMANDS}", "-p", "world:=rooms", "-p",
                          f"stamped:={flag}"], name="teleop")
    # The simulator last, once the trainer has found the demonstrator's cmd_vel: the
    # demonstrator drives from the first scan on, and under load DDS discovery can take
    # longer than the first commands, which the trainer would then never hear.
    _wait(trainer, "the trainer to find the demonstrator",
          lambda: "on /cmd_vel (teleop)" in trainer.output()[1], 60)
    procs.start([*exe("sim_node"), "--ros-args", "-p", "world:=rooms", "-p", "lockstep:=true",
                 "-p", "markers:=false", "-p", f"stamped:={flag}"], name="sim_node")
    assert teleop.wait(180) == 0, teleop.output()[1][-3000:]
    kind = "TwistStamped" if stamped else "Twist"
    assert f"learning from geometry_msgs/msg/{kind} on /cmd_vel (teleop)" in trainer.output()[1]
    assert trainer.stop() == 0, trainer.output()[1][-3000:]
    live = load_rulebase(out)
    counts = live.provenance["live_demonstrations"]
    # (whatever reached the trainer: the demonstrator's own final stop gives no pair)
    assert counts["pairs"] >= COMMANDS - 5, counts
    bag = record / "live_001"
    info, messages = iter_bag_messages(bag)
    assert info.topics["/cmd_vel"].msgtype == f"geometry_msgs/msg/{kind}"
    assert sum(1 for m in messages if m.topic == "/cmd_vel") == counts["commands"]

    replayed = tmp_path / "replayed.json"
    subprocess.run([*exe("fuzzy-avoid"), "train-sl", str(bag), "-o", str(replayed), "--png",
                    "none", "--quiet"], check=True, capture_output=True, text=True)
    again = load_rulebase(replayed)
    assert again.provenance["pairs_trained"] == counts["pairs"]
    np.testing.assert_allclose(live.breakpoints, again.breakpoints, rtol=0, atol=1e-9)
    np.testing.assert_allclose(live.steer, again.steer, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(live.speed, again.speed)
    assert not np.allclose(live.steer, load_rulebase("paper-initial").steer)  # it learned
