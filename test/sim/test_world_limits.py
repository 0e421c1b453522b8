"""Issue 21's world rows: bounded work, sane numbers, one line naming file, field and limit.

Every refusal below happens before the simulator or the learners see the world: loading
is where a world file is judged (``world check``, ``sim_node``, ``train-rl`` all load).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from fuzz.corpus import bounds_world, circle_world, nested_yaml

from conftest import exe
from fuzzy_avoid.cli.app import main
from fuzzy_avoid.errors import WorldError
from sim_node.world import (
    MAX_COORDINATE,
    MAX_OBSTACLES,
    MAX_POLYGON_VERTICES,
    load_world,
    parse_world,
)


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_deep_nesting_is_one_line_naming_the_file_and_the_limit(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, "deep.yaml", "name: deep\nbounds: " + nested_yaml())
    with pytest.raises(WorldError, match=r"deep\.yaml: nested more than 32 levels deep.*"
                                         r"MAX_DEPTH"):
        load_world(path)
    assert main(["world", "check", str(path)]) == 1
    err = capsys.readouterr().err
    assert "MAX_DEPTH" in err and len(err.strip().splitlines()) == 1


def test_a_100000_circle_world_is_refused_by_its_size_before_parsing(tmp_path: Path) -> None:
    path = _write(tmp_path, "many.yaml", circle_world(100_000))
    with pytest.raises(WorldError, match=r"many\.yaml: a file of \d+ bytes, over the limit of "
                                         r"262144 bytes for YAML \(MAX_YAML_BYTES\)"):
        load_world(path)


def test_a_world_of_too_many_obstacles_names_the_field_and_the_limit(tmp_path: Path) -> None:
    text = circle_world(1500)  # small enough to parse, too many to simulate
    with pytest.raises(WorldError, match=rf"w: circles: 1500 obstacles \(circles 1500\), over "
                                         rf"the limit of {MAX_OBSTACLES} \(MAX_OBSTACLES\)"):
        parse_world(text, "w")
    ring = [[5 + 4 * (i % 2 * 0.5 + 0.5) * c, 5 + 4 * (i % 2 * 0.5 + 0.5) * s]
            for i, (c, s) in enumerate(_circle_points(MAX_POLYGON_VERTICES + 1))]
    with pytest.raises(WorldError, match=r"polygons\[0\]: 513 vertices, over the limit of 512"):
        parse_world("bounds: [0, 0, 10, 10]\nstarts: {s: {x: 0.5, y: 0.5, theta: 0}}\n"
                    f"polygons: [{ring}]\n", "w")


def _circle_points(n: int) -> list[tuple[float, float]]:
    import math

    return [(math.cos(2 * math.pi * i / n), math.sin(2 * math.pi * i / n)) for i in range(n)]


def test_a_big_simple_polygon_is_checked_at_once() -> None:
    ring = [[5 + 4 * c, 5 + 4 * s] for c, s in _circle_points(MAX_POLYGON_VERTICES)]
    world = parse_world("bounds: [0, 0, 10, 10]\nstarts: {s: {x: 0.5, y: 0.5, theta: 0}}\n"
                        f"polygons: [{ring}]\n", "w")
    assert len(world.polygons[0]) == MAX_POLYGON_VERTICES
    bow = [[1, 1], [9, 9], [9, 1], [1, 9]]  # edges 0 and 2 cross
    with pytest.raises(WorldError, match="edges 0 and 2 cross"):
        parse_world(f"bounds: [0, 0, 10, 10]\nstarts: {{s: {{x: 0.5, y: 5, theta: 0}}}}\n"
                    f"polygons: [{bow}]\n", "w")


@pytest.mark.parametrize(("low", "high", "problem"), [
    (0.0, 1e-300, r"bounds: a floor of 1e-300 x 1e-300 m cannot hold the robot"),
    (0.0, 0.3, r"bounds: a floor of 0.3 x 0.3 m cannot hold the robot"),
    (-1e300, 1e300, rf"bounds\[0\]: -1e\+300 is beyond the limit of {MAX_COORDINATE:g}"),
], ids=["1e-300", "smaller-than-the-robot", "1e300"])
def test_bounds_must_hold_the_robot_and_be_sane(low: float, high: float, problem: str) -> None:
    with pytest.raises(WorldError, match=rf"odd\.yaml: {problem}"):
        parse_world(bounds_world(low, high), "odd.yaml")


def test_train_rl_refuses_a_world_smaller_than_the_robot(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, "tiny.yaml", bounds_world(0.0, 1e-300))
    code = main(["train-rl", "--init", "paper-initial", "--world", str(path), "--steps", "10",
                 "-o", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code != 0 and "cannot hold the robot" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.json").exists()


@pytest.mark.ros
def test_sim_node_refuses_a_deeply_nested_world_in_one_line(tmp_path: Path,
                                                              ros_domain: int) -> None:
    path = _write(tmp_path, "deep.yaml", "name: deep\nbounds: " + nested_yaml())
    res = subprocess.run([*exe("sim_node"), "--ros-args", "-p", f"world:={path}"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode != 0
    lines = [ln for ln in res.stderr.strip().splitlines() if ln.strip()]
    assert "Traceback" not in res.stderr and "RecursionError" not in res.stderr
    assert any("deep.yaml" in ln and "MAX_DEPTH" in ln for ln in lines), res.stderr
