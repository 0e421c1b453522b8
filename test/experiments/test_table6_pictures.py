"""Table VI's pictures label the shortest path with the table's own p_e."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from fuzzy_avoid.experiments import table6
from fuzzy_avoid.experiments.visibility import DEFAULT_MARGIN
from fuzzy_avoid.plots import navigation as nvp

COURSE = """
name: {name}
bounds: [0, 0, 8, 5]
circles: {circles}
starts: {{start: {{x: 0.8, y: 2.5, theta_deg: 0}}}}
goals: {{goal: [7.2, 2.5]}}
"""


def test_every_picture_labels_the_rows_p_e_to_the_goal_region(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    courses = []
    for name, circles in (("course_2", "[[3.0, 2.5, 0.4], [5.2, 2.3, 0.35]]"),
                          ("course_0", "[]")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(COURSE.format(name=name, circles=circles))
        courses.append(str(path))
    # No controller: only the shortest paths are planned, the rows are what table6.md shows.
    rows = table6.measure([], courses, max_steps=1, margin=DEFAULT_MARGIN)
    labels: dict[str, list[str]] = {}
    save = nvp.save

    def spy(fig: Any, path: Path) -> Path:
        labels[path.name] = [line.get_label() for ax in fig.axes for line in ax.get_lines()
                             if str(line.get_label()).startswith("shortest path")]
        return save(fig, path)

    monkeypatch.setattr(nvp, "save", spy)
    table6.plots(rows, [], tmp_path)
    for row in rows:
        (label,) = labels[f"table6_{row['course']}.png"]
        found = re.fullmatch(r"shortest path, p_e = ([\d.]+) m to the goal region "
                             r"\(0\.2 m around the goal\)", label)
        assert found, label
        # the number table6.md prints for this row (p_e to 3 decimals), not one re-measured
        assert found.group(1) == table6._cm(row["p_e_m"])
        assert row["p_e_m"] < row["p_e_to_goal_m"]  # the region, not the goal's centre
    # the overview shows every course with the same label
    overview = labels["table6_courses.png"]
    assert sorted(overview) == sorted(labels[f"table6_{r['course']}.png"][0] for r in rows)
    assert next(r for r in rows if r["course"] == "course_0")["p_e_m"] == \
        pytest.approx(6.4 - 0.2)
