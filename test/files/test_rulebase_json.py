"""Rule-base files: round trip, format, validation messages, built-in names, atomic saves."""

from __future__ import annotations

import json
import math
import os
import pickle
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import REPO
from fuzzy_avoid.core.constants import RULE_COUNT, X_MAX, X_MIN
from fuzzy_avoid.core.rulebase import RuleBase, paper_initial, rule_label_text
from fuzzy_avoid.files import rulebase_json as io

# ----------------------------------------------------------------------------- helpers


def random_valid_rulebase(rng: np.random.Generator) -> RuleBase:
    x = np.empty((7, 5))
    for i in range(5):
        x1, x3 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
        x2, x4, x6 = np.sort(rng.uniform(X_MIN, X_MAX, 3))
        x5, x7 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
        x[:, i] = (x1, x2, x3, x4, x5, x6, x7)
    x[0, 0], x[6, 4] = X_MIN, X_MAX  # the bounds themselves are allowed
    speed = rng.uniform(*io.SPEED_BOUNDS, RULE_COUNT)
    steer = rng.uniform(*io.STEER_BOUNDS, RULE_COUNT)
    speed[:2] = io.SPEED_BOUNDS
    steer[:2] = io.STEER_BOUNDS
    return RuleBase(x, speed, steer, provenance={
        "made_by": "test", "nested": {"eta": 0.2, "list": [1, 2.5, "x"]}, "unicode": "30°",
    })


def valid_dict() -> dict[str, Any]:
    return json.loads(io.dumps_rulebase(paper_initial()))


def write(tmp_path: Path, data: Any, name: str = "rb.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


# ----------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("seed", range(3))
def test_round_trip_gives_identical_rulebase_and_outputs(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    rb = random_valid_rulebase(rng)
    path = io.save_rulebase(rb, tmp_path / "sub" / "rb.json")  # creates the directory
    back = io.load_rulebase(path)
    assert np.array_equal(back.breakpoints, rb.breakpoints)
    assert np.array_equal(back.speed, rb.speed)
    assert np.array_equal(back.steer, rb.steer)
    assert back.provenance == rb.provenance
    d = rng.uniform(0.0, 3.0, (500, 5))
    assert np.array_equal(back.infer(d), rb.infer(d))  # bit-identical outputs
    assert np.array_equal(back.infer(d[0]), rb.infer(d[0]))
    # and loading a str path works the same as a Path
    assert np.array_equal(io.load_rulebase(str(path)).centres, rb.centres)
    # saving the loaded one reproduces the file byte for byte
    assert io.dumps_rulebase(back) == path.read_text()


def test_file_is_readable_and_self_describing(tmp_path: Path) -> None:
    path = io.save_rulebase(paper_initial(), tmp_path / "rb.json")
    text = path.read_text()
    data = json.loads(text)
    assert data["format"] == "fuzzy_avoid.rulebase"
    assert data["version"] == 1
    assert data["units"] == {"breakpoints": "m", "speed": "m/s", "steer": "rad"}
    assert data["breakpoints"]["d1"] == [0.4, 0.4, 1.2, 1.2, 1.2, 2.0, 2.0]
    assert data["rules"][25] == {"j": 25, "labels": "VN VN FR FR NR", "speed": 0.15,
                                 "steer": data["rules"][25]["steer"]}
    assert data["provenance"]["made_by"] == "fuzzy_avoid.core.rulebase.paper_initial"
    # one rule per line, so a diff of two rule bases reads rule by rule
    rule_lines = [ln for ln in text.splitlines() if '"labels"' in ln]
    assert len(rule_lines) == RULE_COUNT
    assert '"labels": "FR FR FR FR FR"' in rule_lines[-1]
    # full float precision
    assert repr(float(paper_initial().steer[1])) in rule_lines[1]


def test_numpy_values_in_provenance_are_saved_as_json(tmp_path: Path) -> None:
    rb = paper_initial().replace(provenance={"n": np.int64(3), "ese": np.float64(0.25),
                                             "curve": np.array([1.0, 0.5])})
    back = io.load_rulebase(io.save_rulebase(rb, tmp_path / "rb.json"))
    assert back.provenance == {"n": 3, "ese": 0.25, "curve": [1.0, 0.5]}


# ----------------------------------------------------------------------------- built-ins


def test_builtin_names() -> None:
    pi = io.load_rulebase("paper-initial")
    ref = paper_initial()
    assert np.array_equal(pi.breakpoints, ref.breakpoints)
    assert np.array_equal(pi.centres, ref.centres)
    default = io.load_rulebase("default")
    assert default.provenance  # says how it was made
    res = io.default_rulebase_resource()
    assert res.is_file()
    assert Path(str(res)).resolve() == (REPO / "fuzzy_avoid" / "data" / "default_rulebase.json"
                                        ).resolve()
    # the shipped file is itself a valid, canonical rule-base file
    assert io.dumps_rulebase(default) == res.read_text(encoding="utf-8")


def test_builtin_name_as_path_means_a_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(io.RuleBaseFileError, match=r"^default: no such file \(built-in names"):
        io.load_rulebase(Path("default"))
    io.save_rulebase(paper_initial().replace(provenance={"mine": True}), tmp_path / "default")
    assert io.load_rulebase("./default").provenance == {"mine": True}
    assert io.load_rulebase("default").provenance != {"mine": True}  # the name wins


def test_default_is_found_from_any_directory() -> None:
    """importlib.resources, not the working directory: run from / in a fresh interpreter."""
    res = subprocess.run(
        [sys.executable, "-c",
         "from fuzzy_avoid.files.rulebase_json import load_rulebase; "
         "print(len(load_rulebase('default').speed))"],
        capture_output=True, text=True, timeout=60, cwd="/",
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "243"


# ----------------------------------------------------------------------------- validation

Mutation = Callable[[dict[str, Any]], Any]


def _set(path: str, value: Any) -> Mutation:
    def mutate(data: dict[str, Any]) -> Any:
        keys = re.findall(r"[^.\[\]]+", path)
        target: Any = data
        for k in keys[:-1]:
            target = target[int(k)] if k.isdigit() else target[k]
        last = keys[-1]
        if value is _DELETE:
            del target[last]
        elif last.isdigit():
            target[int(last)] = value
        else:
            target[last] = value
        return data
    return mutate


_DELETE = object()


def _swap_rules(data: dict[str, Any]) -> Any:
    data["rules"][3], data["rules"][4] = data["rules"][4], data["rules"][3]
    return data


BAD_CASES: list[tuple[str, Mutation, str]] = [
    ("top-level list", lambda d: [d], r": must hold a JSON object, got a list"),
    ("wrong format", _set("format", "other"), r": format: must be 'fuzzy_avoid.rulebase'"),
    ("no format", _set("format", _DELETE), r": format: must be"),
    ("newer version", _set("version", 2), r": version: 2 is newer than this fuzzy_avoid reads"),
    ("version string", _set("version", "1"), r": version: must be an integer"),
    ("version bool", _set("version", True), r": version: must be an integer"),
    ("version zero", _set("version", 0), r": version: 0 is not a valid version"),
    ("units cm", _set("units.breakpoints", "cm"), r": units.breakpoints: must be 'm' \(SI\)"),
    ("units extra", _set("units.time", "s"), r": units.time: unknown key"),
    ("unknown key", _set("comment", "hi"), r": comment: unknown key"),
    ("missing rules", _set("rules", _DELETE), r": rules: missing"),
    ("missing provenance", _set("provenance", _DELETE), r": provenance: missing"),
    ("provenance list", _set("provenance", [1]), r": provenance: must be an object"),
    ("about not text", _set("about", 3), r": about: must be a string"),
    ("breakpoints list", _set("breakpoints", [[0.4] * 7] * 5), r": breakpoints: must be an obj"),
    ("missing input", _set("breakpoints.d3", _DELETE), r": breakpoints.d3: missing"),
    ("extra input", _set("breakpoints.d6", [0.4] * 7), r": breakpoints.d6: unknown input"),
    ("six breakpoints", _set("breakpoints.d2", [0.4] * 6), r": breakpoints.d2: must be a list "
     r"of 7 numbers x1..x7, got a list of 6"),
    ("string number", _set("breakpoints.d1.0", "0.4"), r": breakpoints.d1\[0\] \(x1\): must be a "
     r"number, got str"),
    ("bool number", _set("breakpoints.d1.0", True),
     r": breakpoints.d1\[0\] \(x1\): must be a number"),
    ("null number", _set("breakpoints.d1.0", None),
     r": breakpoints.d1\[0\] \(x1\): must be a number, got null"),
    ("below x_min", _set("breakpoints.d4.0", 0.29), r": breakpoints.d4\[0\] \(x1\): is 0.29 m, "
     r"outside \[x_min, x_max\]"),
    ("above x_max", _set("breakpoints.d5.6", 2.25), r": breakpoints.d5\[6\] \(x7\): is 2.25 m"),
    ("x1 > x3", _set("breakpoints.d1.0", 1.3), r": breakpoints.d1: VN needs x1 <= x3, got "
     r"x1 = 1.3 > x3 = 1.2"),
    ("x2 > x4", _set("breakpoints.d2.1", 1.3), r": breakpoints.d2: NR needs x2 <= x4"),
    ("x4 > x6", _set("breakpoints.d3.3", 2.1), r": breakpoints.d3: NR needs x4 <= x6"),
    ("x5 > x7", _set("breakpoints.d5.4", 2.1), r": breakpoints.d5: FR needs x5 <= x7"),
    ("242 rules", lambda d: _set("rules", d["rules"][:-1])(d), r": rules: must be a list of "
     r"243 rules, got a list of 242"),
    ("rule not object", _set("rules.7", [0.15, 0.0]), r": rules\[7\]: must be an object"),
    ("wrong labels", _set("rules.17.labels", "VN VN VN VN VN"), r": rules\[17\].labels: is "
     r"'VN VN VN VN VN', but rule 17 is 'VN VN NR FR FR'"),
    ("swapped rules", _swap_rules, r": rules\[3\].j: is 4 at position 3"),
    ("missing steer", _set("rules.9.steer", _DELETE), r": rules\[9\].steer: missing"),
    ("extra rule key", _set("rules.9.weight", 1.0), r": rules\[9\].weight: unknown key"),
    ("speed too high", _set("rules.5.speed", 0.6), r": rules\[5\].speed: is 0.6, outside "
     r"\[0, 0.5\]"),
    ("speed negative", _set("rules.5.speed", -0.01), r": rules\[5\].speed: is -0.01"),
    ("steer too large", _set("rules.200.steer", 1.1), r": rules\[200\].steer: is 1.1, outside "
     r"\[-1.0472, 1.0472\]"),
    ("steer string", _set("rules.200.steer", "left"), r": rules\[200\].steer: must be a number"),
]


@pytest.mark.parametrize(("mutate", "pattern"), [c[1:] for c in BAD_CASES],
                         ids=[c[0] for c in BAD_CASES])
def test_invalid_files_name_file_and_field(tmp_path: Path, mutate: Mutation,
                                           pattern: str) -> None:
    path = write(tmp_path, mutate(valid_dict()))
    with pytest.raises(io.RuleBaseFileError, match="^" + re.escape(str(path)) + pattern) as exc:
        io.load_rulebase(path)
    assert isinstance(exc.value, ValueError)
    assert exc.value.source == str(path)


@pytest.mark.parametrize(("literal", "field"), [
    ("NaN", r"breakpoints.d2\[3\] \(x4\): is nan: must be finite"),
    ("Infinity", r"breakpoints.d2\[3\] \(x4\): is inf: must be finite"),
    ("-Infinity", r"breakpoints.d2\[3\] \(x4\): is -inf: must be finite"),
    ("1e400", r"breakpoints.d2\[3\] \(x4\): is inf: must be finite"),
])
def test_non_finite_numbers_are_named(tmp_path: Path, literal: str, field: str) -> None:
    text = io.dumps_rulebase(paper_initial())
    text = text.replace('"d2": [0.4, 0.4, 1.2, 1.2,', f'"d2": [0.4, 0.4, 1.2, {literal},', 1)
    path = write(tmp_path, text)
    with pytest.raises(io.RuleBaseFileError, match=f"^{re.escape(str(path))}: {field}"):
        io.load_rulebase(path)


def test_non_finite_centre_is_named(tmp_path: Path) -> None:
    data = io.dumps_rulebase(paper_initial())
    lines = data.splitlines()
    k = next(i for i, ln in enumerate(lines) if '"j": 30,' in ln)
    lines[k] = re.sub(r'"steer": [^}]+', '"steer": NaN', lines[k])
    path = write(tmp_path, "\n".join(lines))
    with pytest.raises(io.RuleBaseFileError, match=r": rules\[30\].steer: is nan: must be finite"):
        io.load_rulebase(path)


def test_steer_bound_itself_is_accepted(tmp_path: Path) -> None:
    data = valid_dict()
    data["rules"][0]["steer"] = -math.pi / 3
    data["rules"][1]["steer"] = 2 * math.radians(30.0)  # RL: supervised 30° + 30°
    data["rules"][2]["speed"] = 0.5
    rb = io.load_rulebase(write(tmp_path, data))
    assert rb.steer[0] == -math.pi / 3 and rb.speed[2] == 0.5


@pytest.mark.parametrize(("content", "pattern"), [
    (b"", r"not valid JSON: Expecting value at line 1 column 1"),
    (b"{\"format\": ", r"not valid JSON"),
    (b"\xff\xfe{}", r"not UTF-8 text"),
    (b'{"format": "a", "format": "b"}', r"duplicate key 'format'"),
    (pickle.dumps(paper_initial()), r"not (valid JSON|UTF-8 text)"),
    (b"[" * 100000 + b"]" * 100000, r"not valid JSON"),
])
def test_unparseable_files(tmp_path: Path, content: bytes, pattern: str) -> None:
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    with pytest.raises(io.RuleBaseFileError, match=f"^{re.escape(str(path))}: {pattern}"):
        io.load_rulebase(path)


def test_missing_directory_and_oversized_files(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(io.RuleBaseFileError, match=r"nope.json: no such file$"):
        io.load_rulebase(tmp_path / "nope.json")
    with pytest.raises(io.RuleBaseFileError, match=r": is a directory"):
        io.load_rulebase(tmp_path)
    path = io.save_rulebase(paper_initial(), tmp_path / "rb.json")
    monkeypatch.setattr(io, "MAX_FILE_BYTES", 1000)
    with pytest.raises(io.RuleBaseFileError, match=r"larger than 1000 bytes"):
        io.load_rulebase(path)


# ----------------------------------------------------------------------------- saving


def test_save_refuses_invalid_rulebase_and_leaves_no_trace(tmp_path: Path) -> None:
    target = tmp_path / "rb.json"
    io.save_rulebase(paper_initial(), target)
    before = target.read_bytes()
    speed = paper_initial().speed.copy()
    speed[12] = 0.7
    bad = paper_initial().replace(speed=speed)
    with pytest.raises(io.RuleBaseFileError, match=r"rb.json: rules\[12\].speed: is 0.7"):
        io.save_rulebase(bad, target)
    x = paper_initial().breakpoints.copy()
    x[0, 2] = 1.5  # x1 > x3
    with pytest.raises(io.RuleBaseFileError, match=r"breakpoints.d3: VN needs x1 <= x3"):
        io.save_rulebase(paper_initial().replace(breakpoints=x), target)
    with pytest.raises(io.RuleBaseFileError, match=r"provenance: not valid JSON"):
        io.save_rulebase(paper_initial().replace(provenance={"ese": math.nan}), target)
    with pytest.raises(io.RuleBaseFileError, match=r"provenance: not valid JSON"):
        io.save_rulebase(paper_initial().replace(provenance={"f": object()}), target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rb.json"]  # no temporary files


def test_save_replaces_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "rb.json"
    io.save_rulebase(paper_initial(), target)
    before = target.read_bytes()

    def boom(*_args: object) -> None:
        raise OSError("disk full")

    # a failure while writing (after validation) leaves the old file whole
    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError, match="disk full"):
        io.save_rulebase(paper_initial().replace(provenance={"v": 2}), target)
    monkeypatch.undo()
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rb.json"]
    io.save_rulebase(paper_initial().replace(provenance={"v": 2}), target)
    assert io.load_rulebase(target).provenance == {"v": 2}


def test_check_rulebase_accepts_paper_initial_and_default() -> None:
    io.check_rulebase(paper_initial())
    io.check_rulebase(io.load_rulebase("default"))
    assert rule_label_text(17) == "VN VN NR FR FR"  # the label used in BAD_CASES
