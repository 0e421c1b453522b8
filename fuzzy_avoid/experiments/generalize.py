"""`fuzzy-avoid experiment generalize`: obstacle avoidance in held-out generated worlds.

Not in the paper: the question a robot integrator asks first -- does the node keep the
robot out of trouble in a world nobody trained or tuned it in?  Worlds are drawn by
:mod:`sim_node.worldgen` (discs, boxes, wall segments, corridors, doorways, dead ends)
from seeds of one of two disjoint splits:

* ``tune`` -- world seeds :data:`TUNE_BASE` + i: the only worlds looked at while the
  safety layer's and the filter's parameters were chosen;
* ``report`` (the default) -- world seeds :data:`REPORT_BASE` + i: never used for any
  training or tuning; the figures reported are measured here.

In each world, ``--starts`` random collision-free start poses (clearance
:data:`START_CLEARANCE` from the centre, uniform heading; drawn from the world seed and
``--seed``), then ``--steps`` decision steps (default 300 = 90 s) with **no goal**: the
obstacle-avoidance controller alone drives the robot (no navigator).  A run fails at its
first collision.  Every controller of :mod:`fuzzy_avoid.experiments.baselines` runs from the same
starts with the same noise seeds, under sonar noise n (sigma = n l on every reading) and
two guards: ``safe`` (the sonar filter and the safety layer of :mod:`fuzzy_avoid.core.safety`,
what the avoidance node ships) and ``paper`` (raw readings, no safety layer:
``--no-safety`` measures only this one).

Per controller, guard and noise level: the collision-free rate (share of runs without a
collision), the mean speed (distance covered over the run's time, averaged over runs), the
mean distance covered (m), the share of runs that covered less than :data:`STUCK_DISTANCE`
(stopped or spinning), the share of steps the safety layer turned the robot in place, and
the share of decisions in which the guard changed the controller's command (its
interventions, :data:`fuzzy_avoid.core.guard_decision.INTERVENTIONS`).
``--artifacts`` adds the sonar artifacts of real rings to every run
(:data:`sim_node.artifacts.MEASURED_ARTIFACTS`: specular misses beyond 60 deg of
incidence, 5 % dropouts, 5 % crosstalk; the output names them).
Outputs: ``generalize.md``, ``generalize.json`` and ``generalize_worst.png`` (the worst
runs of the first controller with the first guard: collisions first, then the shortest
distances covered).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.baselines import BASELINES
from fuzzy_avoid.experiments.common import guard_parameters, markdown_table
from fuzzy_avoid.experiments.evaluation import run_navigation
from sim_node.artifacts import MEASURED_ARTIFACTS, SonarArtifacts
from sim_node.worldgen import SPLITS as WORLD_SPLITS
from sim_node.worldgen import generate_world

#: First world seed of each split (world i of a split has seed BASE + i).
TUNE_BASE = WORLD_SPLITS["tune"]
REPORT_BASE = WORLD_SPLITS["report"]
SPLITS = {"tune": TUNE_BASE, "report": REPORT_BASE}
NOISE = (0.0, 0.3, 0.6)
DEFAULT_WORLDS = 25
DEFAULT_STARTS = 20
DEFAULT_STEPS = 300
#: Clearance (m) of every start from the nearest obstacle, centre to obstacle.
START_CLEARANCE = 0.30
#: A run that covered less than this (m) counts as stuck (stopped or spinning).
STUCK_DISTANCE = 1.0
#: Targets checked for the first controller (the shipped default).
TARGETS = {"safe": {0.0: 0.99, 0.3: 0.98}, "paper": {0.0: 0.97}}
TARGET_SPEED = 0.10
#: Budgets of `fuzzy-avoid report --budget tiny|small`.
REPORT_ARGS = {
    "tiny": ["--worlds", "3", "--starts", "4", "--controllers", "default,potential-field"],
    "small": ["--worlds", "10", "--starts", "10"],
}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "generalize", run=_run,
        help="held-out generated worlds, no goal: collision-free rate, speed, distance",
        description="Drive every controller without a goal from random starts in worlds "
        "generated from seeds never used for training or tuning (sim_node.worldgen), "
        "with and without the sonar filter + safety layer, under sonar noise; writes "
        "DIR/generalize.md, DIR/generalize.json and DIR/generalize_worst.png.",
    )
    p.add_argument("--worlds", type=int, default=DEFAULT_WORLDS, metavar="W",
                   help=f"generated worlds (default {DEFAULT_WORLDS})")
    p.add_argument("--starts", type=int, default=DEFAULT_STARTS, metavar="N",
                   help=f"random starts per world (default {DEFAULT_STARTS})")
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS,
                   help=f"steps of 0.3 s per run (default {DEFAULT_STEPS} = 90 s)")
    sk.add_noise(p, NOISE, "sonar noise ratios (default 0,0.3,0.6)")
    sk.add_controllers(p)
    p.add_argument("--split", choices=tuple(SPLITS), default="report",
                   help="world seeds: report (default; never used for tuning) or tune")
    sk.add_no_safety(p, "measure only without the sonar filter and the safety layer")
    sk.add_seed(p, "seed of the starts and the noise")
    p.add_argument("--artifacts", action="store_true",
                   help="measure with the sonar artifacts of real rings on: "
                   f"{MEASURED_ARTIFACTS.describe()} (sim_node.artifacts)")
    sk.add_quiet(p)


def world_seeds(split: str, count: int) -> list[int]:
    """The world seeds of ``count`` worlds of ``split``."""
    return [SPLITS[split] + i for i in range(count)]


def measure(seeds: list[int], controllers: list[Any], noise: list[float],
            guards: dict[str, Any], *, starts: int, steps: int, seed: int,
            progress: Any = None, artifacts: SonarArtifacts | None = None
            ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Run everything; returns the summaries [guard][controller] -> rows per noise level,
    and the recorded runs of the first controller with the first guard.  ``artifacts``:
    sonar artifacts in every run (none when None)."""
    acc: dict[str, dict[str, dict[float, list[Any]]]] = {
        g: {c.name: {n: [] for n in noise} for c in controllers} for g in guards}
    recorded: list[dict[str, Any]] = []
    first_guard = next(iter(guards))
    done = 0
    for wi, ws in enumerate(seeds):
        world = generate_world(ws)
        poses = world.sample_free_poses(starts, np.random.default_rng([seed, ws]),
                                        clearance=START_CLEARANCE)
        for gname, cfg in guards.items():
            for ci, c in enumerate(controllers):
                for ni, n in enumerate(noise):
                    rec = gname == first_guard and ci == 0
                    res = run_navigation(world, c, starts=poses, goal=None, noise=n,
                                         seed=seed * 7919 + wi * 31 + ni, max_steps=steps,
                                         guard=cfg, record=rec, artifacts=artifacts)
                    acc[gname][c.name][n].append(res)
                    if rec:
                        for k in range(res.runs):
                            recorded.append({
                                "world_seed": ws, "noise": n, "start": poses[k].tolist(),
                                "collided": bool(res.collided[k]),
                                "distance_m": float(res.path_length[k]),
                                "steps": int(res.steps[k]),
                                "trajectory": res.trajectories[k][:, :2].round(4).tolist(),
                            })
                    done += res.runs
                    if progress is not None:
                        progress(done)
    results = {g: {name: [_summary(n, acc[g][name][n]) for n in noise] for name in acc[g]}
               for g in acc}
    return results, recorded


def _summary(noise: float, batches: list[Any]) -> dict[str, Any]:
    collided = np.concatenate([b.collided for b in batches])
    dist = np.concatenate([b.path_length for b in batches])
    speed = np.concatenate([b.mean_speed() for b in batches])
    steps = np.concatenate([b.steps for b in batches])
    steer = np.concatenate([b.mean_abs_steer for b in batches])
    turning = [b.turning_steps for b in batches]
    turn_share = (float(np.concatenate(turning).sum() / max(steps.sum(), 1))
                  if all(t is not None for t in turning) else None)
    acted = [b.intervention_steps for b in batches]
    intervention_share = (float(np.concatenate(acted).sum() / max(steps.sum(), 1))
                          if all(a is not None for a in acted) else None)
    per_world = [float(np.mean(~b.collided)) for b in batches]
    return {
        "noise": float(noise), "runs": len(collided),
        "collision_free": float(np.mean(~collided)), "collisions": int(collided.sum()),
        "mean_speed_m_per_s": float(speed.mean()), "mean_distance_m": float(dist.mean()),
        "min_distance_m": float(dist.min()),
        "stuck_share": float(np.mean(dist < STUCK_DISTANCE)),
        "turning_share": turn_share, "intervention_share": intervention_share,
        "mean_abs_steer_rad": float(steer.mean()),
        "worlds_with_collision": int(sum(r < 1.0 for r in per_world)),
    }


def markdown(results: dict[str, Any], missing: dict[str, str], params: dict[str, Any],
             guards: dict[str, Any]) -> str:
    out = ["# Held-out worlds without a goal — collision-free rate, speed, distance", ""]
    out.append(
        f"{params['worlds']} worlds generated by `sim_node.worldgen` from the "
        f"`{params['split']}` split (world seeds {params['world_seeds'][0]} .. "
        f"{params['world_seeds'][-1]}), {params['starts']} random collision-free starts "
        f"per world, {params['steps']} steps of 0.3 s per run ({0.3 * params['steps']:.0f} "
        "s), no goal: the controller alone drives, a run ends at its first collision. "
        "Sonar noise sigma = n l on every reading. Guards: "
        + "; ".join(f"`{g}` = {cfg.describe()}" for g, cfg in guards.items()) + "."
    )
    if "artifacts" in params:
        out += ["", f"**Sonar artifacts on** (`--artifacts`, `sim_node.artifacts`): "
                f"{params['artifacts']['described']}, in every run, every controller and "
                "guard: what the guard gets are the readings with the artifacts."]
    headers = ["controller", "n", "runs", "collision-free", "collisions",
               "worlds with a collision", "mean speed (m/s)", "mean distance (m)",
               "stuck (< 1 m)", "turning in place", "guard interventions",
               "mean |y2| (rad)"]
    for g in results:
        out += ["", f"## Guard `{g}`", ""]
        body = []
        for name, rows in results[g].items():
            for r in rows:
                ts = r["turning_share"]
                gi = r["intervention_share"]
                body.append([
                    f"`{name}`", f"{r['noise']:.1f}", r["runs"], f"{r['collision_free']:.3f}",
                    r["collisions"], r["worlds_with_collision"],
                    f"{r['mean_speed_m_per_s']:.3f}", f"{r['mean_distance_m']:.2f}",
                    f"{r['stuck_share']:.3f}", "—" if ts is None else f"{ts:.3f}",
                    "—" if gi is None else f"{gi:.4f}", f"{r['mean_abs_steer_rad']:.3f}"])
        out.append(markdown_table(headers, body))
    first = next(iter(next(iter(results.values()))), None)
    if first is not None:
        lines = []
        for g, targets in TARGETS.items():
            if g not in results:
                continue
            for n, target in targets.items():
                row = next((r for r in results[g][first] if abs(r["noise"] - n) < 1e-9), None)
                if row is None:
                    continue
                ok = row["collision_free"] >= target
                text = (f"`{g}`, n = {n:.1f}: collision-free >= {target:.2f} — "
                        f"{'met' if ok else 'missed'} ({row['collision_free']:.3f})")
                if g == "safe":
                    sp = row["mean_speed_m_per_s"] >= TARGET_SPEED
                    text += (f", mean speed >= {TARGET_SPEED:.2f} m/s — "
                             f"{'met' if sp else 'missed'} ({row['mean_speed_m_per_s']:.3f}), "
                             f"mean distance {row['mean_distance_m']:.2f} m")
                lines.append(f"- {text}")
        if lines:
            out += ["", f"**Targets for `{first}`:**", "", *lines]
    out += ["", "Controllers: " + "; ".join(f"`{k}` — {v}" for k, v in BASELINES.items()
                                            if any(k in results[g] for g in results)) + "."]
    if missing:
        out += ["", "Not measured (missing):", ""]
        out += [f"- `{k}`: {v}" for k, v in missing.items()]
    out += ["", "Picture: `generalize_worst.png` — the worst runs of the first controller "
            "with the first guard (collisions, marked x, then the shortest distances)."]
    return "\n".join(out) + "\n"


def worst_runs(recorded: list[dict[str, Any]], count: int = 8) -> list[dict[str, Any]]:
    """Collided runs first (earliest collision first), then the shortest distances."""
    return sorted(recorded, key=lambda r: (not r["collided"],
                                           r["steps"] if r["collided"] else r["distance_m"]))[
        :count]


def plot_worst(worst: list[dict[str, Any]], title: str, path: Path) -> Path:
    from fuzzy_avoid.plots import navigation as nvp

    plt = nvp.pyplot()
    n = max(1, len(worst))
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.8 * rows), squeeze=False)
    for k, r in enumerate(worst):
        ax = axes[k // cols][k % cols]
        world = generate_world(r["world_seed"])
        nvp.draw_world(ax, world)
        traj = np.asarray(r["trajectory"])
        nvp.draw_trajectory(ax, traj, "tab:blue", "", r["collided"])
        s = r["start"]
        ax.plot([s[0]], [s[1]], marker=(3, 0, np.degrees(s[2]) - 90), color="black", ms=9)
        what = "collision" if r["collided"] else "no collision"
        ax.set_title(f"seed {r['world_seed']}, n = {r['noise']:.1f}: {what}, "
                     f"{r['distance_m']:.1f} m in {0.3 * r['steps']:.0f} s", fontsize=8)
    for k in range(len(worst), rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle(title)
    fig.tight_layout()
    return nvp.save(fig, path)


def _run(args: argparse.Namespace) -> int:
    if args.worlds < 1 or args.starts < 1 or args.steps < 1:
        raise CliError("--worlds, --starts and --steps must be >= 1", 2)
    noise = sk.parse_noise(args.noise, "0,0.3,0.6")
    controllers, missing = sk.load_controllers(args.controllers, "generalize")
    guards = sk.guards(args.no_safety)
    seeds = world_seeds(args.split, args.worlds)
    out = sk.output_dir(args)
    total = len(seeds) * len(guards) * len(controllers) * len(noise) * args.starts
    bar = sk.progress(total, "generalize", args.quiet)
    artifacts = MEASURED_ARTIFACTS if args.artifacts else None
    results, recorded = measure(seeds, controllers, noise, guards, starts=args.starts,
                                steps=args.steps, seed=args.seed,
                                progress=lambda d: bar.update(d), artifacts=artifacts)
    bar.close(total)
    worst = worst_runs(recorded)
    pic = plot_worst(worst, f"worst runs of {controllers[0].name}, guard {next(iter(guards))}",
                     out / "generalize_worst.png")
    params = {"split": args.split, "worlds": args.worlds, "world_seeds": seeds,
              "starts": args.starts, "steps": args.steps, "noise": noise, "seed": args.seed,
              "controllers": [c.name for c in controllers], "guards": list(guards),
              "start_clearance_m": START_CLEARANCE, "no_safety": bool(args.no_safety)}
    if artifacts is not None:
        params["artifacts"] = {**artifacts.as_dict(), "described": artifacts.describe()}
    data = {"results": results, "missing": missing,
            "guards": {g: cfg.describe() for g, cfg in guards.items()},
            "guard_parameters": {g: guard_parameters(cfg) for g, cfg in guards.items()},
            "worst_runs": worst, "pictures": [pic.name],
            "controller_provenance": sk.controller_provenance(controllers)}
    sk.finish(out, "generalize", data, markdown(results, missing, params, guards), params)
    return 0
