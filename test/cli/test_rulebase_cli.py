"""`fuzzy-avoid rulebase show|eval|export|plot`, run as a user would: in a subprocess."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.rulebase import paper_initial, paper_initial_breakpoints
from fuzzy_avoid.files import fll
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase


def run(*args: str, stdin: str | None = None, cwd: Path | None = None
        ) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fuzzy_avoid", "rulebase", *args], input=stdin,
        capture_output=True, text=True, timeout=120, cwd=cwd,
    )


def assert_clean_error(res: subprocess.CompletedProcess[str], *fragments: str) -> None:
    """Non-zero exit, no traceback, the message on stderr naming what is wrong."""
    assert res.returncode != 0
    assert "Traceback" not in res.stderr
    assert res.stdout == ""
    message = [ln for ln in res.stderr.splitlines() if "error" in ln]
    assert len(message) == 1, res.stderr
    for fragment in fragments:
        assert fragment in message[0], res.stderr


@pytest.fixture
def trained_like(tmp_path: Path) -> Path:
    """A rule base with distinct centres, saved as JSON."""
    rng = np.random.default_rng(0)
    rb = paper_initial().replace(speed=rng.uniform(0, 0.5, 243),
                                 steer=rng.uniform(-0.5, 0.5, 243),
                                 provenance={"made_by": "test_rulebase_cli"})
    return save_rulebase(rb, tmp_path / "rb.json")


# ----------------------------------------------------------------------------- show


def test_show_prints_summary_and_every_rule(trained_like: Path) -> None:
    res = run("show", str(trained_like))
    assert res.returncode == 0, res.stderr
    rb = load_rulebase(trained_like)
    out = res.stdout
    assert f"rule base: {trained_like}" in out
    assert "made_by: test_rulebase_cli" in out
    assert "coverage: complete" in out
    rule_lines = [ln for ln in out.splitlines() if "->" in ln and ln.strip()[:1].isdigit()]
    assert len(rule_lines) == 243
    j, labels_speed_steer = rule_lines[25].split(None, 1)
    assert j == "25"
    labels, values = labels_speed_steer.split("->")
    assert labels.split() == ["VN", "VN", "FR", "FR", "NR"]
    speed, steer_deg = (float(v) for v in values.split())
    assert speed == pytest.approx(rb.speed[25], abs=1e-4)
    assert steer_deg == pytest.approx(np.degrees(rb.steer[25]), abs=1e-3)  # degrees


def test_show_measures_rule_coverage_on_bags(tmp_path: Path) -> None:
    from support.bags import messages_of, recording_of, write_rosbag
    from support.drive import drive

    ranges, _, _ = drive(300, seed=3)
    bag = write_rosbag(tmp_path / "drive", messages_of(recording_of(ranges)))
    res = run("show", "paper-initial", "--bags", str(bag))
    assert res.returncode == 0, res.stderr
    line = next(ln for ln in res.stdout.splitlines() if ln.startswith("rule coverage: "))
    covered = int(line.split()[2].split("/")[0])
    assert 0 < covered < 243 and "of 300 inputs" in line
    res = run("show", "paper-initial", "--bags", str(tmp_path / "missing"))
    assert_clean_error(res, "missing")


@pytest.mark.parametrize("name", ["default", "paper-initial"])
def test_show_builtin_names(name: str, tmp_path: Path) -> None:
    res = run("show", name, cwd=tmp_path)  # found without the source tree as cwd
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith(f"rule base: {name} (")


def test_show_warns_about_coverage_gaps(tmp_path: Path) -> None:
    x = paper_initial_breakpoints()
    x[5, 2], x[4, 2] = 1.1, 1.4  # d3: NR ends at 1.1, FR starts at 1.4 (x4 <= x6 still holds)
    x[3, 2] = 1.0
    path = save_rulebase(paper_initial().replace(breakpoints=x), tmp_path / "gap.json")
    res = run("show", str(path))
    assert res.returncode == 0, res.stderr
    assert "coverage: 1 GAP(S)" in res.stdout
    assert "d3: no set fires on [1.1, 1.4] m (NR ends before FR)" in res.stdout
    assert "warning" in res.stderr and "d3: no set fires" in res.stderr


# ----------------------------------------------------------------------------- eval


def test_eval_five_distances_full_precision(trained_like: Path) -> None:
    d = [0.437, 0.437, 1.562, 1.562, 0.762]
    res = run("eval", str(trained_like), *map(str, d))
    assert res.returncode == 0, res.stderr
    speed, steer = _labelled(res.stdout)
    ref = load_rulebase(trained_like).infer(d)
    assert [speed, steer] == ref.tolist()  # repr round trip: exact
    lines = res.stdout.splitlines()
    assert lines[0].endswith(" m/s") and "rad per step" in lines[1]
    assert f"({math.degrees(steer):+.3f} deg, {'left' if steer > 0 else 'right'})" in lines[1]


def _labelled(stdout: str) -> tuple[float, float]:
    """speed and steer from 'speed V m/s' / 'steer V rad per step (...)'."""
    values = {}
    for line in stdout.splitlines():
        name, value, *_ = line.split()
        values[name] = float(value)
    assert set(values) == {"speed", "steer"}, stdout
    return values["speed"], values["steer"]


def test_eval_help_says_which_directions_the_distances_cover() -> None:
    res = run("eval", "--help")
    text = " ".join(res.stdout.split())
    for fragment in ("d1 left s01-s03", "d3 ahead s07-s09", "d5 right s13-s15", "m/s",
                     "rad per step", "A positive steer turns left"):
        assert fragment in text


def test_eval_accepts_tails_and_negative_numbers() -> None:
    res = run("eval", "paper-initial", "-1", "0.1", "5", "2.3", "100")
    assert res.returncode == 0, res.stderr
    assert list(_labelled(res.stdout)) == paper_initial().infer(
        [-1, 0.1, 5, 2.3, 100]).tolist()


def test_eval_csv_rows_to_stdout(trained_like: Path, tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    d = rng.uniform(0.3, 2.3, (50, 5))
    csv_in = tmp_path / "in.csv"
    # plain floats: repr of a numpy 2 scalar is 'np.float64(...)', which no CSV holds
    csv_in.write_text("d1,d2,d3,d4,d5\n" + "\n".join(",".join(repr(v) for v in row)
                                                   for row in d.tolist())
                      + "\n\n# trailing comment\n")
    res = run("eval", str(trained_like), "--csv", str(csv_in))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == "speed,steer"  # a header in gives a header out
    got = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert np.array_equal(got, load_rulebase(trained_like).infer(d))
    # without a header, and from stdin
    res = run("eval", "default", "--csv", "-", stdin="1,1,1,1,1\n0.5, 0.5, 0.5, 0.5, 0.5\n")
    assert res.returncode == 0, res.stderr
    rows = [[float(v) for v in ln.split(",")] for ln in res.stdout.splitlines()]
    assert rows == load_rulebase("default").infer([[1] * 5, [0.5] * 5]).tolist()


@pytest.mark.parametrize(("content", "fragment"), [
    ("1,1,1,1,1\n1,1,1,1\n", "line 2: expected 5 distances, got 4"),
    ("1,1,1,1,1\n\n1,1,abc,1,1\n", "line 3: not a distance: 'abc'"),
    ("1,1,1,1,1\n1,1,1,nan,1\n", "line 2: d4 is nan"),
    ("1,1,1,1,1\nd1,d2,d3,d4,d5\n", "line 2: not a distance: 'd1'"),  # header only first
])
def test_eval_csv_bad_rows_name_the_line(tmp_path: Path, content: str, fragment: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(content)
    res = run("eval", "default", "--csv", str(path))
    assert_clean_error(res, str(path), fragment)


# ----------------------------------------------------------------------------- export


def test_export_json_and_fll(trained_like: Path, tmp_path: Path) -> None:
    rb = load_rulebase(trained_like)
    res = run("export", str(trained_like), "-o", str(tmp_path / "copy.json"))
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "copy.json").read_text() == trained_like.read_text()
    res = run("export", str(trained_like), "-o", str(tmp_path / "out.FLL"))
    assert res.returncode == 0, res.stderr
    back = fll.read_fll(tmp_path / "out.FLL")
    assert np.array_equal(back.centres, rb.centres)
    assert np.array_equal(back.breakpoints, rb.breakpoints)
    # an exported FLL file is itself accepted as FILE
    res = run("eval", str(tmp_path / "out.FLL"), "1", "1", "1", "1", "1")
    assert list(_labelled(res.stdout)) == rb.infer([1.0] * 5).tolist()
    res = run("export", "paper-initial", "-o", str(tmp_path / "pi.json"))
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "pi.json").read_text())["rules"][242]["labels"] == \
        "FR FR FR FR FR"


def test_export_refuses_other_suffixes(tmp_path: Path) -> None:
    for name in ("out.txt", "out"):
        res = run("export", "default", "-o", str(tmp_path / name))
        assert_clean_error(res, str(tmp_path / name), "unknown output type", ".json", ".fll")
        assert not (tmp_path / name).exists()


# ----------------------------------------------------------------------------- plot


def test_plot_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "rb.png"
    res = run("plot", "default", "-o", str(out))
    assert res.returncode == 0, res.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000  # a real picture, not an empty canvas
    res = run("plot", "paper-initial", "-o", str(tmp_path / "s.svg"), "--surface", "1", "3",
              "--others", "1.0")
    assert res.returncode == 0, res.stderr
    assert "<svg" in (tmp_path / "s.svg").read_text()[:500]


@pytest.mark.parametrize(("args", "fragments"), [
    (["-o", "x.jpg"], ["x.jpg", "unknown image type"]),
    (["-o", "x.png", "--surface", "2", "2"], ["--surface needs two different inputs"]),
    (["-o", "x.png", "--surface", "0", "6"], ["--surface needs two different inputs"]),
])
def test_plot_bad_arguments(tmp_path: Path, args: list[str], fragments: list[str]) -> None:
    res = run("plot", "default", *args, cwd=tmp_path)
    assert_clean_error(res, *fragments)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- errors


def _bad_json(tmp_path: Path) -> Path:
    path = tmp_path / "bad.json"
    data = json.loads(save_rulebase(paper_initial(), tmp_path / "ok.json").read_text())
    data["rules"][7]["steer"] = 3.0
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("action", [["show"], ["eval", "X", "1", "1", "1", "1", "1"],
                                    ["export", "X", "-o", "o.json"], ["plot", "X", "-o", "o.png"]])
def test_bad_file_is_one_line_error_for_every_action(tmp_path: Path, action: list[str]) -> None:
    bad = _bad_json(tmp_path)
    args = [str(bad) if a == "X" else a for a in action]
    if action == ["show"]:
        args = ["show", str(bad)]
    res = run(*args, cwd=tmp_path)
    assert_clean_error(res, str(bad), "rules[7].steer", "outside")
    assert not (tmp_path / "o.json").exists() and not (tmp_path / "o.png").exists()


@pytest.mark.parametrize(("args", "fragments", "code"), [
    (["show", "missing.json"], ["missing.json: no such file"], 1),
    (["show", "missing"], ["missing: no such file (built-in names: paper-initial, default)"], 1),
    (["eval", "default", "1", "1"], ["needs five distances", "got 2"], 2),
    (["eval", "default", "1", "1", "1", "1", "1", "1"], ["needs five distances", "got 6"], 2),
    (["eval", "default", "1", "1", "x", "1", "1"], ["not a distance in metres: 'x'"], 2),
    (["eval", "default", "1", "1", "inf", "1", "1"], ["distances must be finite"], 2),
    (["eval", "default", "--csv", "nope.csv"], ["nope.csv: cannot read"], 1),
    (["eval", "default", "1", "1", "1", "1", "1", "--csv", "nope.csv"], ["not both"], 2),
    (["eval", "default", "--csv", "nope.csv", "1", "1"], ["unrecognized arguments: 1 1"], 2),
    (["eval", "broken.fll", "1", "1", "1", "1", "1"], ["broken.fll: line 1"], 1),
    (["frobnicate"], ["invalid choice"], 2),
])
def test_bad_arguments_are_one_line_errors(tmp_path: Path, args: list[str],
                                           fragments: list[str], code: int) -> None:
    (tmp_path / "broken.fll").write_text("this is not FLL\n")
    res = run(*args, cwd=tmp_path)
    assert res.returncode == code, res.stderr
    assert_clean_error(res, *fragments)


def test_no_action_prints_help() -> None:
    res = run()
    assert res.returncode == 2
    assert "show" in res.stderr and "export" in res.stderr


# ----------------------------------------------------------------------------- diff


def test_diff_lists_the_moved_rules_with_their_use_in_held_out_worlds(tmp_path: Path) -> None:
    a = paper_initial()
    steer = np.array(a.steer)
    steer[242] += math.radians(3.0)  # all far: the rule a free robot uses most
    steer[0] -= math.radians(1.0)
    b = save_rulebase(a.replace(steer=steer), tmp_path / "b.json")
    res = run("diff", "paper-initial", str(b), "--worlds", "1", "--starts", "2", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["rules_moved"] == 2 and data["steer_moved"] == 2
    rules = {r["rule"]: r for r in data["rules"]}
    assert set(rules) == {0, 242}
    usage = [r["usage"] for r in data["rules"]]
    assert usage == sorted(usage, reverse=True) and usage[0] > 0  # the most used first
    assert rules[242]["d_steer_deg"] == pytest.approx(3.0)
    assert 0 < data["usage_weighted"]["share_of_use_in_moved_rules"] <= 1
    text = run("diff", "paper-initial", str(b), "--no-usage")
    assert text.returncode == 0 and "rules moved" in text.stdout
    assert "2 of 243" in text.stdout and "usage" not in text.stdout.split("rules moved")[0]
