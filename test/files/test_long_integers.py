"""Integers too long for Python or for a float, in the files users write by hand.

A YAML integer of thousands of digits used to end in Python's digit-limit ``ValueError``
(a traceback from ``world check``, the simulator's ``world:=`` and everything reading a bag's
metadata.yaml); one of a few hundred digits in an ``OverflowError`` where a world used it as a
float.  Each is a one-line error naming the file and the field.  (A bag's metadata.yaml is
tested in test/bag/test_bag_faults.py.)
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from conftest import exe
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.errors import WorldError
from fuzzy_avoid.files import rulebase_json
from fuzzy_avoid.files.yaml_safe import YamlError, load_yaml
from sim_node.world import load_world

BIG = "9" * 5000

WORLD = """name: w
bounds: [0, 0, 4, 3]
circles:
  - {x: 2.0, y: 1.5, r: R}
starts:
  start: {x: 0.5, y: 0.5, theta: 0.0}
"""


def test_world_check_names_file_and_field_of_a_5000_digit_integer(tmp_path: Path) -> None:
    world = tmp_path / "bigint.yaml"
    world.write_text(WORLD.replace("R", BIG))
    res = subprocess.run([*exe("fuzzy-avoid"), "world", "check", str(world)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 1
    assert "Traceback" not in res.stderr and len(res.stderr.splitlines()) == 1, res.stderr
    assert f"{world}: circles[0].r (line 4): an integer of 5000 digits" in res.stderr
    assert len(res.stderr) < 300  # the digits are counted, not quoted


@pytest.mark.parametrize(("value", "digits"), [
    ("1" + "0" * 400, 401),  # Python reads it, but it is no float: OverflowError before
    ("-" + BIG, 5000),
    ("!!int " + BIG, 5000),  # an explicit tag goes to the int constructor
    ("0x" + "f" * 300, 300),  # hex is read at any length, but is no float either
])
def test_integers_beyond_the_float_range_are_named_in_a_world(tmp_path: Path, value: str,
                                                              digits: int) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(WORLD.replace("R", value))
    with pytest.raises(WorldError) as exc:
        load_world(world)
    assert str(exc.value) == (f"{world}: circles[0].r (line 4): an integer of {digits} "
                              "digits, beyond the range of any number")


def test_the_path_names_sequences_mappings_and_keys() -> None:
    with pytest.raises(YamlError, match=r"^a\[1\]\.b \(line 3\): an integer of 5000 digits"):
        load_yaml(f"a:\n  - 1\n  - {{b: {BIG}}}\n")
    with pytest.raises(YamlError, match=r"^m\.9{37}\.\.\. \(key\) \(line 2\): an integer"):
        load_yaml(f"m:\n  ? {BIG}\n  : x\n")  # a key too: named short
    with pytest.raises(YamlError, match=r"^the document \(line 1\): an integer of 5000"):
        load_yaml(BIG)
    with pytest.raises(YamlError, match=r"^k \(line 1\): not an integer: 'abc'$"):
        load_yaml("k: !!int abc")
    with pytest.raises(YamlError, match=r"^k \(line 1\): not a number: 'abc'$"):
        load_yaml("k: !!float abc")


def test_numbers_within_the_float_range_still_read() -> None:
    near = int("1" * 309)  # 1.1e308 < the largest float
    assert load_yaml(f"a: {'1' * 309}\nb: 0x1F\nc: 1_000\nd: 19700101000000000000\n"
                     f"e: {BIG}.5\n") == {"a": near, "b": 31, "c": 1000,
                                          "d": 19700101000000000000, "e": float("inf")}


@pytest.mark.parametrize(("old", "new", "field"), [
    ('"version": 1', f'"version": {BIG}', r"version: must be an integer, got inf"),
    ('"d2": [0.4, 0.4, 1.2, 1.2,', f'"d2": [0.4, 0.4, 1.2, {BIG},',
     r"breakpoints.d2\[3\] \(x4\): is inf: must be finite"),
])
def test_a_5000_digit_integer_in_a_rule_base_names_its_field(tmp_path: Path, old: str,
                                                             new: str, field: str) -> None:
    text = rulebase_json.dumps_rulebase(paper_initial())
    assert old in text
    path = tmp_path / "bigint.json"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(rulebase_json.RuleBaseFileError,
                       match=f"^{re.escape(str(path))}: {field}$"):
        rulebase_json.load_rulebase(path)
