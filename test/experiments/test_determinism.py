"""A command and its seed give the same JSON (issue 24.1): results that move between runs of
one commit are not results.

Each experiment runs twice, in fresh processes, at a budget of seconds, the way
``scripts/readme_figures.py`` runs them (numpy's plain loops: its SIMD loops round a complex
product's last bit by where the arrays lie in memory, and a trajectory that passes a
threshold there diverges; docs/design.md, "The simulator"), and the two JSON files must
agree in everything but measured times and the provenance's date and cost.  The learning
curve also runs with ``--jobs 2``: its worker processes finish in any order, and the JSON
must not show it.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from conftest import REPO


def _figures() -> ModuleType:
    spec = importlib.util.spec_from_file_location("readme_figures_for_determinism",
                                                  REPO / "scripts" / "readme_figures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


figures = _figures()

#: experiment -> (its JSON's name, arguments of a seconds-long run).
SMALL: dict[str, tuple[str, list[str]]] = {
    "table3": ("table3", ["--max-samples", "300"]),
    "table5": ("table5", ["--runs", "1", "--steps", "300", "--beside", "none"]),
    "compare": ("compare", ["--runs", "1", "--steps", "300", "--worlds", "corridor"]),
    "table6": ("table6", ["--controllers", "default"]),
    "table7": ("table7", ["--runs", "3", "--noise", "0,0.6", "--controllers", "default"]),
    "generalize": ("generalize", ["--worlds", "1", "--starts", "3", "--controllers",
                                  "default", "--noise", "0,0.6"]),
    "learning-curve": ("learning_curve", ["--variants", "paper,shared", "--from",
                                          "supervised", "--steps", "0,200", "--worlds", "1",
                                          "--starts", "2", "--setup-worlds", "1"]),
}


def _run(experiment: str, out: Path, extra: list[str]) -> dict[str, object]:
    name, args = SMALL[experiment]
    done = subprocess.run([sys.executable, "-m", "fuzzy_avoid", "experiment", experiment,
                           "-o", str(out), *args, *extra], capture_output=True, text=True,
                          cwd=REPO, env={**os.environ, **figures.plain_loops()})
    assert done.returncode == 0, done.stderr[-2000:]
    data: dict[str, object] = figures.strip(json.loads((out / f"{name}.json").read_text()))
    return data


@pytest.mark.slow
@pytest.mark.parametrize("experiment", sorted(SMALL))
def test_two_runs_of_one_command_give_the_same_json(experiment: str, tmp_path: Path) -> None:
    first = _run(experiment, tmp_path, [])  # one directory: results name their files
    second = _run(experiment, tmp_path, [])
    assert figures.differences(first, second, experiment) == []


@pytest.mark.slow
def test_the_learning_curve_does_not_depend_on_its_worker_processes(tmp_path: Path) -> None:
    one = _run("learning-curve", tmp_path, [])
    two = _run("learning-curve", tmp_path, ["--jobs", "2"])
    for data in (one, two):
        data["provenance"]["parameters"].pop("jobs")  # type: ignore[index, attr-defined]
    assert figures.differences(one, two, "learning_curve") == []


def test_the_comparison_sees_a_moved_figure() -> None:
    """The check can fail: a figure moved in the last digit is a difference."""
    a = {"results": [{"SI": 0.7, "ms": 1.0}]}
    b = {"results": [{"SI": 0.7000000000000001, "ms": 2.0}]}
    assert figures.differences(a, b) == [".results[0].SI: committed 0.7, re-run "
                                         "0.7000000000000001"]
