"""`fuzzy-avoid bag info|recover` on bags written by fuzzy_avoid.bag.writer (no ROS needed)."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
from pathlib import Path

import pytest
from support.bag_messages import T0, FakeClock, range_cdr, twist_cdr

from conftest import exe
from fuzzy_avoid.bag.metadata import TopicSpec, qos_profile_dict
from fuzzy_avoid.bag.writer import BagRecorder
from fuzzy_avoid.cli.app import main

STEPS = 40


def demo_bag(path: Path, close: bool = True) -> BagRecorder:
    """A small demonstration: 24 sonars then one cmd_vel per 0.3 s step."""
    clock = FakeClock()
    rec = BagRecorder(path, clock_ns=lambda: clock.ns, monotonic=lambda: clock.mono,
                      custom_data={"source": "test"})
    rec.open()
    qos = (qos_profile_dict(),)
    for k in range(1, 25):
        rec.add_topic(TopicSpec(f"/sonar/s{k:02d}", "sensor_msgs/msg/Range", qos))
    rec.add_topic(TopicSpec("/cmd_vel", "geometry_msgs/msg/Twist", qos))
    for i in range(STEPS):
        for k in range(1, 25):
            rec.write(f"/sonar/s{k:02d}", clock.ns, range_cdr(0.5 + 0.01 * k, sec=i))
        rec.write("/cmd_vel", clock.ns + 1_000_000, twist_cdr(0.15, -0.5))
        clock.advance(0.3)
        rec.tick()
    if close:
        rec.close()
    else:
        rec.abort()
    return rec


def test_info_lists_topics_counts_duration_and_pairs(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    demo_bag(tmp_path / "demo")
    assert main(["bag", "info", str(tmp_path / "demo")]) == 0
    out = capsys.readouterr().out
    assert "closed cleanly" in out
    assert f"messages:   {STEPS * 25}" in out
    assert f"duration:   {(STEPS - 1) * 0.3 + 0.001:.3f} s" in out
    assert "/sonar/s07  sensor_msgs/msg/Range" in out and f"{STEPS:>8}" in out
    assert "/cmd_vel" in out and "geometry_msgs/msg/Twist" in out
    assert f"training pairs: {STEPS} (read_pairs, time step 0.3 s)" in out
    assert "custom:     source: test" in out

    assert main(["bag", "info", "--json", str(tmp_path / "demo")]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["closed"] and report["messages"] == STEPS * 25
    assert report["training_pairs"]["pairs"] == STEPS
    assert {t["name"]: t["count"] for t in report["topics"]}["/cmd_vel"] == STEPS
    assert report["start_ns"] == T0


def test_info_on_an_unclosed_bag_then_recover(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rec = demo_bag(tmp_path / "killed", close=False)
    assert main(["bag", "info", str(tmp_path / "killed")]) == 0
    out = capsys.readouterr().out
    assert "NOT CLOSED" in out and "fuzzy-avoid bag recover" in out
    assert f"messages:   {rec.written_count}" in out
    assert "training pairs: " in out and "training pairs: 0" not in out

    assert main(["bag", "recover", str(tmp_path / "killed")]) == 0
    out = capsys.readouterr().out
    assert f"{rec.written_count} messages indexed" in out
    assert "original kept as killed_0.mcap.unrecovered" in out
    assert main(["bag", "info", str(tmp_path / "killed")]) == 0
    assert "closed cleanly" in capsys.readouterr().out
    assert main(["bag", "recover", str(tmp_path / "killed")]) == 0
    assert "nothing to do" in capsys.readouterr().out


def test_recover_without_backup(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demo_bag(tmp_path / "k2", close=False)
    assert main(["bag", "recover", "--no-backup", str(tmp_path / "k2")]) == 0
    assert sorted(p.name for p in (tmp_path / "k2").iterdir()) == ["k2_0.mcap",
                                                                   "metadata.yaml"]
    capsys.readouterr()


def test_info_of_a_bag_without_pairs_says_why(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rec = BagRecorder(tmp_path / "nocmd")
    rec.open()
    rec.add_topic(TopicSpec("/sonar/s01", "sensor_msgs/msg/Range"))
    rec.write("/sonar/s01", T0, range_cdr(1.0))
    rec.close()
    assert main(["bag", "info", str(tmp_path / "nocmd")]) == 0
    assert "training pairs: 0 (" in capsys.readouterr().out


def test_errors_are_one_line_without_traceback(tmp_path: Path) -> None:
    for args in (["bag", "info", str(tmp_path / "missing")],
                 ["bag", "recover", str(tmp_path / "missing")],
                 ["bag", "info", "--time-step", "-1", str(tmp_path)]):
        result = subprocess.run([*exe("fuzzy-avoid"), *args], capture_output=True, text=True,
                                timeout=120)
        assert result.returncode != 0
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert result.stderr.startswith("fuzzy-avoid: error:")
        assert "Traceback" not in result.stderr


def test_info_on_the_mcap_of_an_unclosed_bag_advises_a_recover_that_works(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = demo_bag(tmp_path / "killed", close=False)
    mcap = tmp_path / "killed" / "killed_0.mcap"
    assert main(["bag", "info", str(mcap)]) == 0
    out = capsys.readouterr().out
    advice = re.search(r"NOT CLOSED .*run `(fuzzy-avoid bag recover [^`]+)`", out)
    assert advice, out
    command = shlex.split(advice.group(1))
    assert command[-1] == str(tmp_path / "killed")  # the bag directory, not the file
    assert main(command[1:]) == 0  # the advice works as printed
    assert f"{rec.written_count} messages indexed" in capsys.readouterr().out
    assert main(["bag", "info", str(mcap)]) == 0
    assert "closed cleanly" in capsys.readouterr().out
    # and recover, given the file, names the same directory
    result = subprocess.run([*exe("fuzzy-avoid"), "bag", "recover", str(mcap)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert f"`fuzzy-avoid bag recover {tmp_path / 'killed'}`" in result.stderr


def test_info_on_an_mcap_outside_its_directorys_bag_says_to_move_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    demo_bag(tmp_path / "b")
    demo_bag(tmp_path / "k", close=False)
    stray = tmp_path / "b" / "stray.mcap"  # not listed in b/metadata.yaml
    (tmp_path / "k" / "k_0.mcap").rename(stray)
    assert main(["bag", "info", str(stray)]) == 0
    out = capsys.readouterr().out
    assert "stray.mcap is not one of the files of the bag in" in out
    assert f"bag recover {tmp_path / 'b'}" not in out


@pytest.mark.parametrize(("content", "problem"), [
    ("rosbag2_bagfile_information: [not, a, mapping\n",
     "metadata.yaml: unreadable metadata (invalid YAML at line 2"),
    ("foo: 1\n", "metadata.yaml: no 'rosbag2_bagfile_information' mapping"),
    ("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n",
     "metadata.yaml: incomplete metadata (no relative_file_paths, duration, starting_time, "
     "message_count, topics_with_message_count in rosbag2_bagfile_information)"),
])
def test_info_says_what_is_wrong_with_a_metadata_yaml(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, problem: str) -> None:
    bag = tmp_path / "gm"
    demo_bag(bag)
    (bag / "metadata.yaml").write_text(content)
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert f"metadata:   {bag / problem}" in out, out
    assert "no metadata.yaml" not in out  # it is there, but unreadable or incomplete
    assert f"NOT CLOSED (its metadata.yaml is unreadable or incomplete): showing what is " \
           f"readable; run `fuzzy-avoid bag recover {bag}`" in out
    assert "1 warning(s)" in out and "\n  warning: " in out  # the warning itself is shown
    assert main(["bag", "info", "--json", str(bag)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert problem in report["metadata_problem"] and report["training_pairs"]["warnings"]
    assert main(["bag", "recover", str(bag)]) == 0
    assert "rebuilt metadata.yaml" in capsys.readouterr().out
    assert main(["bag", "info", str(bag)]) == 0
    assert "closed cleanly" in capsys.readouterr().out


def test_info_names_the_files_a_metadata_yaml_lists_but_the_bag_lacks(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "mf"
    demo_bag(bag)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("  relative_file_paths:\n",
                                             "  relative_file_paths:\n  - gone_1.mcap\n"))
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert f"metadata:   {meta} lists gone_1.mcap, not in the bag directory" in out, out
    assert "NOT CLOSED (its metadata.yaml lists files that are not there)" in out
