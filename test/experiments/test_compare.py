"""The §V-B measures on hand-made data, and the compare / rl-variants experiments end to end
on tiny budgets."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.experiments import _rl_common as rc
from fuzzy_avoid.experiments import shipped


def test_quiet_start() -> None:
    hits = np.zeros((10, 3), dtype=bool)
    hits[[1, 6], 0] = True  # stretches: 0 (1 step), 2..5 (4 steps), 7..9 (3 steps)
    hits[:, 1] = True  # never quiet
    assert rc.quiet_start(hits, quiet=4) == [2, None, 0]
    assert rc.quiet_start(hits, quiet=3) == [2, None, 0]
    assert rc.quiet_start(hits, quiet=5) == [None, None, 0]


def test_revisit_fraction_loop_vs_line() -> None:
    t = np.arange(600)
    circle = np.column_stack([np.cos(t * 2 * math.pi / 60), np.sin(t * 2 * math.pi / 60)])
    line = np.column_stack([0.05 * t, np.zeros_like(t, dtype=float)])
    assert rc.revisit_fraction(circle) > 0.85  # every lap after the first revisits
    assert rc.revisit_fraction(line) == 0.0
    back_forth = np.column_stack([np.abs((t % 40) - 20) * 0.05, np.zeros(600)])
    assert rc.revisit_fraction(back_forth) > 0.9


class _World:
    bounds = (0.0, 0.0, 20.0, 20.0)


def test_trapped_needs_a_small_repeated_loop() -> None:
    t = np.arange(3000)
    small = np.column_stack([5 + np.cos(t / 10), 5 + np.sin(t / 10), t * 0.0])
    tour = np.column_stack([10 + 8 * np.cos(t / 500), 10 + 8 * np.sin(t / 500), t * 0.0])
    big_loop = np.column_stack([10 + 9 * np.cos(t / 150), 10 + 9 * np.sin(t / 150), t * 0.0])
    poses = np.stack([small, tour, big_loop], axis=1)
    assert rc.trapped(poses, _World()) == [True, False, False]


def test_zigzag_measure() -> None:
    wiggle = np.radians(np.tile([5.0, -5.0], 50))
    smooth = np.radians(np.linspace(0, 20, 100))
    small = np.radians(np.tile([0.5, -0.5], 50))
    mean_abs, flips = rc.zigzag(np.column_stack([wiggle, smooth, small]))
    assert mean_abs[0] == pytest.approx(10.0)
    assert flips.tolist() == pytest.approx([1.0, 0.0, 0.0])  # small wiggles are below 2 deg


def test_greedy_replay_of_the_initial_rule_base_matches_inference() -> None:
    from fuzzy_avoid.core.rulebase import paper_initial
    from sim_node.sim import Simulator
    from sim_node.world import load_world

    world = load_world("corridor")
    rb = paper_initial()
    start = np.array([tuple(world.default_start)])
    rep = rc.greedy_replay(world, np.array(rb.breakpoints),
                           np.stack([rb.speed, rb.steer])[None], start, 50)
    sim = Simulator(world, start=tuple(start[0]), collision_policy="backtrack")
    from fuzzy_avoid.core.sensing import group_distances

    for t in range(50):
        d, _ = group_distances(sim.scan())
        y = rb.infer(d)
        assert rep["steer"][t, 0] == pytest.approx(y[1], abs=1e-12)
        sim.step(*y)
        np.testing.assert_allclose(rep["poses"][t, 0], tuple(sim.pose), atol=1e-9)


def _run(args: list[str]) -> int:
    return main(args)


def test_compare_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    code = _run(["experiment", "compare", "-o", str(out), "--runs", "2", "--steps", "300",
                 "--worlds", "corridor", "--init", "paper-initial", "--replay-steps", "200",
                 "--quiet"])
    assert code == 0
    data = json.loads((out / "compare.json").read_text())
    res = data["results"]
    assert set(res) == {"RL alone / corridor", "mixed / corridor",
                        "mixed, eq. 9 failure / corridor"}
    alone, mixed = res["RL alone / corridor"], res["mixed / corridor"]
    zone = res["mixed, eq. 9 failure / corridor"]
    assert alone["parameters"]["spg"] is False and mixed["parameters"]["spg"] is True
    assert mixed["parameters"]["failure"] == "contact" and zone["parameters"]["failure"] == "zone"
    assert alone["init"].startswith("paper initial")
    for r in (alone, mixed, zone):
        assert len(r["collisions"]) == 2 and len(r["trapped"]) == 2
        assert len(r["eq9_failures"]) == 2
        assert sum(sum(q) for q in r["collisions_per_quarter"]) == sum(r["collisions"])
        assert all(s is None or 0 <= s <= 300 for s in r["steps_until_2000_collision_free"])
        assert len(r["zigzag_flip_rate"]) == 2
    md = (out / "compare.md").read_text()
    assert "| corridor | RL alone |" in md and "| corridor | mixed |" in md
    assert "| corridor | mixed, eq. 9 failure |" in md
    # from paper-initial the robot enters the zone: eq. 9 failures are counted, and with
    # failure="zone" they end trials before any contact
    assert sum(alone["eq9_failures"]) > 0 and sum(zone["eq9_failures"]) > 0
    for name in data["pngs"]:
        assert (out / name).stat().st_size > 5000
    assert data["provenance"]["parameters"]["runs"] == 2
    code = _run(["experiment", "compare", "-o", str(tmp_path / "nz"), "--runs", "1",
                 "--steps", "50", "--worlds", "corridor", "--init", "paper-initial",
                 "--replay-steps", "20", "--no-zone", "--quiet"])
    assert code == 0
    assert set(json.loads((tmp_path / "nz" / "compare.json").read_text())["results"]) == {
        "RL alone / corridor", "mixed / corridor"}


def test_rl_variants_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "rv"
    code = _run(["experiment", "rl-variants", "-o", str(out), "--runs", "1", "--steps", "200",
                 "--world", "corridor", "--init", "paper-initial", "--replay-steps", "50",
                 "--quiet"])
    assert code == 0
    data = json.loads((out / "rl_variants.json").read_text())
    assert [(r["eligibility"], r["psi"]) for r in data["results"]] == [
        (e, p) for e in ("printed", "perturbation") for p in (0.5, 1.0, 2.0)]
    assert data["best_eligibility"] in ("printed", "perturbation", None)
    assert "Verdict from these numbers" in (out / "rl_variants.md").read_text()


def test_supervised_start_is_trained_once_per_process_and_kept_in_the_output(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from support.bags import messages_of, recording, write_rosbag

    bags = tmp_path / "bags"
    bags.mkdir()
    write_rosbag(bags / "demo_a", messages_of(recording(120, seed=1)))
    monkeypatch.setattr(shipped, "shipped_bags", lambda: [bags / "demo_a"])
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setattr(rc, "_SUPERVISED", {})
    calls = []
    real = rc.supervised_from_bags

    def counting(*a: object, **k: object):  # type: ignore[no-untyped-def]
        calls.append(1)
        return real(*a, **k)  # type: ignore[arg-type]

    monkeypatch.setattr(rc, "supervised_from_bags", counting)
    rb1, desc = rc.resolve_init("supervised", tmp_path / "out1")
    rb2, _ = rc.resolve_init("supervised", tmp_path / "out2")
    assert len(calls) == 1  # the second experiment reuses the cached result
    np.testing.assert_array_equal(rb1.steer, rb2.steer)
    assert (tmp_path / "out1" / "supervised_init.json").is_file()
    assert (tmp_path / "out2" / "supervised_init.json").is_file()
    assert "demo_a" in desc and rb1.provenance["supervised"]["pairs"] == 120
    # a changed bag set is trained anew
    write_rosbag(bags / "demo_b", messages_of(recording(80, seed=2)))
    monkeypatch.setattr(shipped, "shipped_bags", lambda: [bags / "demo_a", bags / "demo_b"])
    rb3, _ = rc.resolve_init("supervised", tmp_path / "out3")
    assert len(calls) == 2 and rb3.provenance["supervised"]["pairs"] == 200
    # nothing outside the output directories (it went to ~/.cache/fuzzy_avoid)
    assert not (tmp_path / "cache").exists() and not (tmp_path / "home").exists()


def test_supervised_start_without_bags_says_so(monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path) -> None:
    monkeypatch.setattr(shipped, "shipped_bags", lambda: [])
    with pytest.raises(FileNotFoundError, match="--init FILE"):
        rc.resolve_init("supervised", tmp_path)
