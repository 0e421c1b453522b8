"""`fuzzy-avoid demo --quick`: the whole pipeline over ROS with tiny budgets (a smoke test).

It records a short demonstration (teleop demonstrator + sim_node), trains (trainer:
supervised + a few RL steps), navigates an unseen course with the avoidance node and writes
the summary and the report.  A demo whose robot does not reach the goal, or collides, fails
(exit 1, with the reason).
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from conftest import exe

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_quick_demo_runs_every_stage(ros_domain: int, tmp_path: Path) -> None:
    out = tmp_path / "demo"
    res = subprocess.run([*exe("fuzzy-avoid"), "demo", "--quick", "-o", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert "Traceback" not in res.stdout + res.stderr
    assert "FAILED" not in res.stdout + res.stderr, res.stdout[-3000:] + res.stderr[-3000:]
    for stage in ("1/4 record", "2/4 train", "3/4 navigate", "4/4 report", "summary:"):
        assert stage in res.stdout
    nav = re.search(r"navigation over ROS in course_\d: (.*), \d+ collisions, path ([\d.]+) m "
                    r"\(shortest to the goal region ([\d.]+) m", res.stdout)
    assert nav, res.stdout[-3000:]
    if nav.group(1) == "reached the goal":
        # Measured from the course's start: no path to the goal region is shorter than the
        # visibility-graph one (up to its 2 cm clearance margin).
        assert float(nav.group(2)) >= 0.99 * float(nav.group(3)), nav.group(0)
    assert (out / "bags" / "demonstration" / "metadata.yaml").is_file()
    rb = json.loads((out / "trained_rulebase.json").read_text())
    assert "trainer" in json.dumps(rb["provenance"])
    assert (out / "demo_navigation.png").stat().st_size > 10_000
    assert (out / "demo.md").read_text().startswith("# fuzzy_avoid demo")
    assert (out / "report" / "report.md").is_file()
    assert (out / "courses" / "table6.json").is_file()
    logs = sorted(p.name for p in (out / "logs").iterdir())
    assert any("avoidance" in n for n in logs) and any("trainer" in n for n in logs)


def test_output_of_a_previous_demo_is_replaced_and_other_directories_are_kept(
        tmp_path: Path) -> None:
    from fuzzy_avoid.demo.pipeline import MARKER, prepare_output
    from fuzzy_avoid.errors import DemoError

    out = tmp_path / "demo_out"
    prepare_output(out)  # new directory
    (out / "bags").mkdir()
    (out / "bags" / "old.mcap").write_bytes(b"x")
    prepare_output(out)  # a previous demo's output: replaced, empty but for the marker
    assert sorted(p.name for p in out.iterdir()) == [MARKER]

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(DemoError, match="not written by the demo"):
        prepare_output(mine)
    assert (mine / "thesis.tex").read_text() == "precious"
    empty = tmp_path / "empty"
    empty.mkdir()
    prepare_output(empty)  # an empty directory is fine
    assert (empty / MARKER).is_file()


def test_a_failed_navigation_is_a_failed_demo_and_has_no_relative_error() -> None:
    from fuzzy_avoid.demo.pipeline import NavResult

    ok = NavResult("course_9", True, 0, 8.8, 60.0, 10.0, 8.35, [])
    assert ok.failure() is None and ok.relative_error == pytest.approx(0.45 / 8.35)
    stuck = NavResult("course_9", False, 109, 6.4, 40.0, 9.0, 8.35, [], stuck=True)
    assert stuck.relative_error is None
    assert stuck.failure() == "the robot did not reach the goal (stuck); 109 collisions"
    assert "E_r n/a: not arrived" in stuck.summary()
    bumped = NavResult("course_9", True, 1, 9.0, 60.0, 10.0, 8.35, [])
    assert bumped.failure() == "1 collision"


def test_the_demo_runs_on_an_exported_domain_id(monkeypatch: pytest.MonkeyPatch) -> None:
    from fuzzy_avoid.demo import pipeline as demo
    from fuzzy_avoid.errors import DemoError

    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    with demo._domain() as dom:
        assert dom == 42
    monkeypatch.setenv("ROS_DOMAIN_ID", "robot")
    with pytest.raises(DemoError, match="ROS_DOMAIN_ID='robot' is not a domain id"):
        demo._domain()
    monkeypatch.delenv("ROS_DOMAIN_ID")
    with demo._domain() as dom:
        assert 0 <= dom <= demo.MAX_DOMAIN_ID
