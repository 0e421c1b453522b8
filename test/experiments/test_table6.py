"""`fuzzy-avoid experiment table6` end to end on small course files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzzy_avoid.cli.app import main

COURSE = """
name: {name}
bounds: [0, 0, 8, 5]
circles: {circles}
starts: {{start: {{x: 0.8, y: 2.5, theta_deg: 0}}}}
goals: {{goal: [7.2, 2.5]}}
"""


@pytest.fixture
def courses(tmp_path: Path) -> list[Path]:
    out = []
    for name, circles in (("course_2", "[[3.0, 2.5, 0.4], [5.2, 2.3, 0.35]]"),
                          ("course_0", "[]")):
        p = tmp_path / f"{name}.yaml"
        p.write_text(COURSE.format(name=name, circles=circles))
        out.append(p)
    return out


def test_table6_writes_markdown_json_and_pictures(tmp_path: Path, courses: list[Path],
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    code = main(["experiment", "table6", "-o", str(out), "--quiet", "--courses",
                 ",".join(map(str, courses)), "--controllers", "potential-field,paper-initial"])
    assert code == 0
    data = json.loads((out / "table6.json").read_text())
    rows = {r["course"]: r for r in data["rows"]}
    assert set(rows) == {"course_2", "course_0"}
    for row in rows.values():
        for name in ("potential-field", "paper-initial"):
            r = row["results"][name]
            assert r["p_e_m"] == pytest.approx(row["p_e_m"])
            assert r["E_r"] == pytest.approx((r["p_a_m"] - r["p_e_m"]) / r["p_e_m"])
            assert r["result"] in ("arrived", "collision", "timeout")
            assert 0 <= r["mean_d_ae_m"] <= r["max_d_ae_m"]
    empty = rows["course_0"]
    assert empty["p_e_m"] == pytest.approx(6.4 - 0.2)  # straight, to the goal region
    pf = empty["results"]["potential-field"]
    assert pf["result"] == "arrived" and abs(pf["E_r"]) < 0.02
    assert rows["course_2"]["p_e_m"] > empty["p_e_m"]
    md = (out / "table6.md").read_text()
    assert "paper p_a" in md and "| course_2 | 2 |" in md and "Produced by" in md
    assert "9.308" not in md  # no 9-obstacle course here: its paper row is not shown
    assert "4.241" in md  # the paper's 0-obstacle row sits beside course_0
    for name in ("table6_courses.png", "table6_course_2.png", "table6_course_0.png"):
        assert (out / name).stat().st_size > 10_000
    assert str(out / "table6.md") in capsys.readouterr().out


def test_table6_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "table6", "-o", str(tmp_path), "--max-steps", "0"]) == 2
    assert main(["experiment", "table6", "-o", str(tmp_path), "--courses",
                 str(tmp_path / "nope.yaml"), "--controllers", "potential-field"]) == 1
    assert main(["experiment", "table6", "-o", str(tmp_path), "--controllers", "bogus"]) == 1
    err = capsys.readouterr().err
    assert "nope.yaml" in err and "unknown controller 'bogus'" in err
    assert "Traceback" not in err
