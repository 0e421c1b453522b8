"""The `ros2 launch fuzzy_avoid FILE ...` command lines of the docs, checked statically.

Each recipe of a launch file's docstring, docs/ros.md and the README must be one a user can
copy: the file exists, every argument is NAME:=VALUE as `ros2 launch` accepts it (an empty
value -- the `prefix:=""` the docs once gave -- is refused there with "malformed launch
argument", though LaunchService takes it), the file or one it includes declares NAME, the
required arguments are given, and a value that reaches a node parameter is one the node
accepts.  test/launch_runs/ runs recipes for real where `ros2 launch` exists.
"""

from __future__ import annotations

import importlib.util

import pytest
from support.launch_files import (
    Recipe,
    all_recipes,
    check_value,
    closure,
    launch_files,
    malformed,
    node_parameters,
    parsed,
    recipes_in,
)

RECIPES = all_recipes()


def _problems(recipe: Recipe) -> list[str]:
    """What is wrong with one recipe (nothing: it is good)."""
    if recipe.file not in launch_files():
        return [f"no launch file {recipe.file}"]
    arguments = closure(recipe.file)
    given: dict[str, str] = {}
    problems = []
    for word in recipe.arguments:
        if word.startswith("-"):
            continue  # an option of ros2 launch itself (--show-args, --debug)
        if malformed(word):
            problems.append(f"ros2 launch refuses {word!r} (NAME:=VALUE, VALUE not empty)")
            continue
        name, text = word.split(":=", 1)
        given[name] = text
        if name not in arguments:
            problems.append(f"{recipe.file} has no argument {name!r}")
    required = [a for a, default in arguments.items() if default is None]
    problems += [f"{recipe.file} needs {a}:=..." for a in required if a not in given]
    files = [recipe.file, *parsed(recipe.file).included()]
    for name in files:
        for _spec, param, arg, kind in node_parameters(parsed(name)):
            if arg in given:
                try:
                    check_value(f"{arg}:={given[arg]}", param, given[arg], kind)
                except AssertionError as exc:
                    problems.append(str(exc))
    return problems


def test_the_docs_give_recipes() -> None:
    where = {r.where for r in RECIPES}
    assert {"docs/ros.md", "README.md"} <= where
    # every launch file shows how to run it
    assert {f"launch/{name}" for name in launch_files()} <= where


@pytest.mark.parametrize("recipe", RECIPES, ids=lambda r: f"{r.where}:{r.file}")
def test_a_recipe_runs_as_written(recipe: Recipe) -> None:
    assert _problems(recipe) == [], recipe


def test_the_check_catches_what_it_is_for() -> None:
    text = "\n".join([
        'ros2 launch fuzzy_avoid sim_teleop_record.launch.py record:=x prefix:=""',
        "ros2 launch fuzzy_avoid sim_avoidance.launch.py wrold:=rooms",
        "ros2 launch fuzzy_avoid sim_trainer.launch.py rl_steps:=10",
        "ros2 launch fuzzy_avoid sim_avoidance.launch.py lockstep:=maybe",
        "ros2 launch fuzzy_avoid nowhere.launch.py",
        "ros2 launch fuzzy_avoid sim_avoidance.launch.py \\\n    world:=course_9 goal:=9.4,3.5",
    ])
    found = recipes_in(text, "test")
    assert [r.arguments for r in found][-1] == ("world:=course_9", "goal:=9.4,3.5")
    complaints = [_problems(r) for r in found]
    assert "refuses 'prefix:='" in complaints[0][0]
    assert "no argument 'wrold'" in complaints[1][0]
    assert "needs output:=" in complaints[2][0]
    assert "lockstep" in complaints[3][0]
    assert "no launch file" in complaints[4][0]
    assert complaints[5] == []


@pytest.mark.skipif(importlib.util.find_spec("ros2launch") is None,
                    reason="ros2launch is not importable (not on PyPI; every ROS 2 install "
                           "has it): the rule is ros2launch.api.parse_launch_arguments'")
def test_the_rule_is_ros2_launchs_own() -> None:  # pragma: no cover - a ROS install
    from ros2launch.api.api import parse_launch_arguments

    for word in ["prefix:=", "prefix:=''", ":=x", "a:=b", "a:=b:=c", "a:=", "a:=:=", "ab"]:
        try:
            parse_launch_arguments([word])
            refused = False
        except RuntimeError:
            refused = True
        assert refused == malformed(word), word
