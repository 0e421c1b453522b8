"""World files as users write them: YAML 1.2 floats, duplicate keys, alias bombs."""

from __future__ import annotations

import time

import pytest

from fuzzy_avoid.errors import WorldError
from sim_node.world import parse_world

BASE = """name: w
bounds: [0, 0, 4, 3]
circles:
  - {x: 2.0, y: 1.5, r: 0.3}
starts:
  start: {x: 0.5, y: 0.5, theta: 0.0}
"""


def test_yaml_1_2_floats_are_numbers() -> None:
    world = parse_world(BASE.replace("r: 0.3", "r: 3e-1"), "w.yaml")
    assert world.circles[0][2] == pytest.approx(0.3)
    with pytest.raises(WorldError, match=r"w\.yaml: bounds.*must be finite"):
        parse_world(BASE.replace("[0, 0, 4, 3]", "[0, 0, 4, 1e400]"), "w.yaml")


def test_duplicate_keys_are_refused_with_their_line() -> None:
    text = BASE + "bounds: [0, 0, 9, 9]\n"
    with pytest.raises(WorldError, match=r"w\.yaml: duplicate key 'bounds' at line 7 "
                                         r"\(first at line 2\)"):
        parse_world(text, "w.yaml")


def test_an_alias_bomb_is_refused_quickly_and_quoted_short() -> None:
    levels = ["a: &a [x, x, x, x, x, x, x, x, x]"]
    for name, prev in zip("bcdefg", "abcdef", strict=True):
        levels.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    bomb = "\n".join(levels) + "\nbounds: [" + ", ".join(["*g"] * 9) + "]\n"
    assert len(bomb) < 600
    started = time.process_time()
    with pytest.raises(WorldError) as exc:
        parse_world(bomb, "bomb.yaml")
    assert time.process_time() - started < 5.0  # not the 38 s (and 2.9 GB) of expanding it
    assert "bomb.yaml" in str(exc.value) and "aliases" in str(exc.value)
    assert len(str(exc.value)) < 300


def test_a_long_bad_value_is_quoted_short() -> None:
    text = BASE.replace("[0, 0, 4, 3]", "[" + ", ".join(["1"] * 5000) + "]")
    with pytest.raises(WorldError) as exc:
        parse_world(text, "w.yaml")
    assert len(str(exc.value)) < 300 and "w.yaml: bounds" in str(exc.value)
