"""`fuzzy-avoid experiment table7`: robustness to sensor noise (Table VII, Figs. 11 and 12).

§VI-C: the navigation task s1 -> g1 in laboratory L4 (world ``lab_l4``), R runs (the paper:
1000) for each noise ratio n = 0, 0.1, ..., 0.6, where every sonar reading is drawn from a
Gaussian with mean d (the true distance) and standard deviation n d.  All R runs of one
noise level step together on the batch simulator (:mod:`fuzzy_avoid.experiments.evaluation`).  With
``--noise-model inputs`` the readings are exact and the noise is put on the five inputs d_i
of eq. (1) instead (the other reading of the paper's text, see
:mod:`fuzzy_avoid.experiments.evaluation`; rule-base controllers only).  Per noise level:

* SI (Definition 1): the share of runs that reach the goal without collision (a run that
  has not arrived within the time limit counts as a failure too);
* SSI (Definition 2, rad): the mean over runs of each run's mean |y2|, the absolute
  steering angle per step;
* VSI (Definition 3, m/s; cm/s beside the paper): the mean over runs of each run's mean
  |v_t - v_(t-1)|, the absolute velocity change per step.

Every controller runs inside the guard the avoidance node ships (the sonar filter and the
safety layer of :mod:`fuzzy_avoid.core.safety`); the same runs without them (raw readings, no
safety layer: the paper's method as published) are measured beside
(``results_no_safety`` in the JSON); ``--no-safety`` measures only those.  Under the
``inputs`` model the navigator's free-path distances get the same noise as the rule
base's inputs (:class:`fuzzy_avoid.experiments.evaluation.InputNoise`); the filter and the safety
layer then read exact readings, which the Markdown says.

Every controller of :mod:`fuzzy_avoid.experiments.baselines` is measured the same way.  Outputs:
``table7.md`` (each controller beside the paper's Table VII), ``table7.json``,
``table7_fig12.png`` (SI, SSI, VSI against n) and ``table7_fig11.png`` (one run of the first
controller without noise: its path over the shortest path, and velocity, acceleration,
angular velocity and angular acceleration over time).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.navigator import GOAL_TOLERANCE
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.baselines import BASELINES
from fuzzy_avoid.experiments.common import guard_parameters, markdown_table
from fuzzy_avoid.experiments.evaluation import (
    FuzzyController,
    InputNoise,
    motion_profile,
    path_metrics,
    run_navigation,
)
from fuzzy_avoid.experiments.visibility import Obstacles, shortest_path
from sim_node.world import load_world

NOISE = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
#: Table VII as printed: n -> (SSI rad, VSI cm/s, SI).
PAPER: dict[float, tuple[float, float, float]] = {
    0.0: (0.0297, 0.29, 1.000),
    0.1: (0.0344, 0.37, 1.000),
    0.2: (0.0390, 0.46, 1.000),
    0.3: (0.0416, 0.57, 0.996),
    0.4: (0.0466, 0.69, 0.990),
    0.5: (0.0523, 0.79, 0.982),
    0.6: (0.0602, 0.98, 0.973),
}
#: Where the noise goes (:mod:`.evaluation`): every sonar reading, or the five inputs.
NOISE_MODELS = ("readings", "inputs")
#: How each model is described in the Markdown.
MODEL_TEXT = {
    "readings": "Gaussian noise on every sonar reading, sigma = n l",
    "inputs": "exact readings, Gaussian noise on the five inputs d_i of eq. (1), "
              "sigma = n d_i, clipped to [d_min, d_max], and the same noise on the "
              "navigator's two free-path distances d_g and d_c (the fusion sees as noisy "
              "a world as the rule base); the sonar filter and the safety layer read the "
              "exact readings, so under this model they only show what they cost "
              "without noise to reject",
}
DEFAULT_RUNS = 1000
DEFAULT_MAX_STEPS = 2000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "table7", run=_run,
        help="Table VII: SI, SSI, VSI of the s1 -> g1 task in lab_l4 under sensor noise",
        description="R runs of s1 -> g1 in lab_l4 for each noise ratio n = 0 ... 0.6 on the "
        "batch simulator, for every controller; writes DIR/table7.md, DIR/table7.json, "
        "DIR/table7_fig12.png and DIR/table7_fig11.png.",
    )
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="R",
                   help=f"runs per noise level and controller (default {DEFAULT_RUNS})")
    sk.add_controllers(p)
    sk.add_noise(p, NOISE, "noise ratios (default 0,0.1,...,0.6)")
    p.add_argument("--world", default="lab_l4")
    p.add_argument("--start", default="s1")
    p.add_argument("--goal", default="g1")
    p.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS,
                   help=f"time limit per run in steps of 0.3 s (default {DEFAULT_MAX_STEPS})")
    p.add_argument("--noise-model", choices=NOISE_MODELS, default="readings",
                   help="readings (default): sigma = n l on every sonar reading; inputs: "
                   "exact readings, sigma = n d_i on the five inputs of eq. (1) (rule bases "
                   "only)")
    sk.add_seed(p)
    sk.add_no_safety(p)
    sk.add_quiet(p)


def _cell(world: Any, c: Any, n: float, run_seed: int, *, runs: int, start: str, goal: str,
          max_steps: int, noise_model: str, tick: Any, guard: Any) -> dict[str, Any]:
    """The summary of ``runs`` runs of controller ``c`` at noise level ``n``."""
    if noise_model == "inputs":
        res = run_navigation(world, InputNoise(c, n, seed=run_seed), runs=runs, start=start,
                             goal=goal, noise=0.0, seed=run_seed, max_steps=max_steps,
                             progress=tick, guard=guard)
    else:
        res = run_navigation(world, c, runs=runs, start=start, goal=goal, noise=n,
                             seed=run_seed, max_steps=max_steps, progress=tick, guard=guard)
    summary = res.summary()
    summary["noise"] = float(n)  # under the inputs model the simulator's is 0
    summary["noise_model"] = noise_model
    summary["VSI_cm_per_s"] = 100.0 * summary["VSI_m_per_s"]
    return summary


def measure_guards(world: Any, controllers: list[Any], noise: list[float], guards: list[Any],
                   *, runs: int, start: str, goal: str, max_steps: int, seed: int,
                   noise_model: str = "readings", progress: Any = None
                   ) -> list[dict[str, list[dict[str, Any]]]]:
    """:func:`measure` for each of ``guards``, one result per guard, cell by cell: each
    controller and noise level under every guard before the next, so the work's mix (a
    guarded run costs several unguarded ones) stays the same all along and the progress
    line's rate, hence its ETA, holds for the work left.  Each cell has its own seed, so
    the order changes no result."""

    out: list[dict[str, list[dict[str, Any]]]] = [{} for _ in guards]
    done = 0
    for ci, c in enumerate(controllers):
        for res in out:
            res[c.name] = []
        for ni, n in enumerate(noise):
            for gi, guard in enumerate(guards):
                base = done

                def tick(k: int, base: int = base) -> None:
                    if progress is not None:
                        progress(base + k)

                out[gi][c.name].append(_cell(
                    world, c, n, seed + 1000 * ci + ni, runs=runs, start=start, goal=goal,
                    max_steps=max_steps, noise_model=noise_model, tick=tick, guard=guard))
                done += runs
                if progress is not None:
                    progress(done)
    return out


def measure(world: Any, controllers: list[Any], noise: list[float], *, runs: int,
            start: str, goal: str, max_steps: int, seed: int, noise_model: str = "readings",
            progress: Any = None, guard: Any = None) -> dict[str, list[dict[str, Any]]]:
    """SI/SSI/VSI summaries per controller and noise level (``noise_model``: where the
    noise goes, :data:`NOISE_MODELS`; ``inputs`` needs rule-base controllers; ``guard``: a
    :class:`fuzzy_avoid.core.safety.GuardConfig` around every controller, None = off)."""

    return measure_guards(world, controllers, noise, [guard], runs=runs, start=start,
                          goal=goal, max_steps=max_steps, seed=seed, noise_model=noise_model,
                          progress=progress)[0]


def _rows(rows: list[dict[str, Any]]) -> list[list[Any]]:
    body = []
    for s in rows:
        paper = PAPER.get(round(s["noise"], 3))
        body.append([
            f"{s['noise']:.1f}", f"{s['SSI_rad']:.4f}", f"{s['VSI_cm_per_s']:.2f}",
            f"{s['SI']:.3f}", s["collisions"], s["timeouts"],
            f"{s['mean_time_s_arrived']:.1f}" if s["mean_time_s_arrived"] else "—",
            *((f"{paper[0]:.4f}", f"{paper[1]:.2f}", f"{paper[2]:.3f}") if paper
              else ("—", "—", "—")),
        ])
    return body


_HEADERS = ["n", "SSI (rad)", "VSI (cm/s)", "SI", "collisions", "timeouts", "mean time (s)",
            "paper SSI", "paper VSI", "paper SI"]


def markdown(results: dict[str, list[dict[str, Any]]], missing: dict[str, str], runs: int,
             world: str, start: str, goal: str, max_steps: int,
             fig11: dict[str, Any] | None = None, noise_model: str = "readings",
             guard: str = "off (raw readings, no safety layer)",
             no_safety: dict[str, list[dict[str, Any]]] | None = None) -> str:
    out = ["# Table VII — robustness to sensor noise", ""]
    out.append(
        f"Task {start} -> {goal} in `{world}`, {runs} runs per noise level and controller "
        f"on the batch simulator (noise model `{noise_model}`: {MODEL_TEXT[noise_model]}), "
        "navigator of "
        f"`fuzzy_avoid.core.navigator`, time limit {max_steps} steps of 0.3 s (a timeout counts "
        "as a failure for SI). SSI in rad per step, VSI in cm/s per step (as the paper). "
        f"Guard: {guard}."
    )
    names = list(results)
    for name in names:
        out += ["", f"## `{name}` — {BASELINES.get(name, 'rule-base file')}", ""]
        out.append(markdown_table(_HEADERS, _rows(results[name])))
        if no_safety and name in no_safety:
            out += ["", "Without the guard (`--no-safety`: raw readings, no safety layer):", ""]
            out.append(markdown_table(_HEADERS, _rows(no_safety[name])))
    if names:
        first = names[0]
        worst = max(results[first], key=lambda s: s["noise"])
        ok_si = worst["SI"] >= 0.97
        ok_ssi = worst["SSI_rad"] <= 0.06
        out += ["", f"**Targets for `{first}` at n = {worst['noise']:.1f}:** SI >= 0.97 — "
                f"{'met' if ok_si else 'missed'} ({worst['SI']:.3f}); SSI <= 0.06 rad — "
                f"{'met' if ok_ssi else 'missed'} ({worst['SSI_rad']:.4f})."]
    if fig11 is not None:
        r = fig11["ranges"]
        out += ["", f"**Fig. 11** (`{fig11['controller']}`, one run without noise): "
                f"{'arrived' if fig11['arrived'] else 'did not arrive'} after "
                f"{fig11['time_s']:.1f} s, path {fig11['p_a_m']:.2f} m (shortest "
                f"{fig11['p_e_m']:.2f} m to the goal region); acceleration within "
                f"({100 * r['a'][0]:.1f}, "
                f"{100 * r['a'][1]:.1f}) cm/s² (paper: (-10, 15)), angular acceleration "
                f"within ({r['alpha'][0]:.2f}, {r['alpha'][1]:.2f}) rad/s² (paper: "
                "(-2.0, 1.5)); the first step's start from rest is included."]
    if missing:
        out += ["", "Not measured (missing):", ""]
        out += [f"- `{k}`: {v}" for k, v in missing.items()]
    out += ["", "Pictures: `table7_fig12.png` (SI, SSI, VSI against n, with the paper's), "
            "`table7_fig11.png` (one run without noise: path, v, a, omega, alpha)."]
    return "\n".join(out) + "\n"


def plot_fig12(results: dict[str, list[dict[str, Any]]], path: Path) -> Path:
    from fuzzy_avoid.plots import navigation as nvp

    plt = nvp.pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    keys = (("SI", "SI", 1.0), ("SSI_rad", "SSI (rad)", 1.0), ("VSI_cm_per_s", "VSI (cm/s)", 1.0))
    pn = sorted(PAPER)
    paper_cols = {"SI": [PAPER[n][2] for n in pn], "SSI_rad": [PAPER[n][0] for n in pn],
                  "VSI_cm_per_s": [PAPER[n][1] for n in pn]}
    for ax, (key, label, _) in zip(axes, keys, strict=True):
        for j, (name, rows) in enumerate(results.items()):
            ax.plot([r["noise"] for r in rows], [r[key] for r in rows], marker="o",
                    color=nvp.COLOURS[j % len(nvp.COLOURS)], label=name)
        ax.plot(pn, paper_cols[key], ls="--", marker="s", color="black", label="paper")
        ax.set_xlabel("noise ratio n")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Fig. 12: smoothness and safety versus noise rate")
    fig.tight_layout()
    return nvp.save(fig, path)


def fig11(world: Any, controller: Any, start: str, goal: str, max_steps: int,
          path: Path, guard: Any = None) -> dict[str, Any]:
    """One noise-free run: path over the shortest path + v, a, omega, alpha over time."""

    from fuzzy_avoid.plots import navigation as nvp

    runs = run_navigation(world, controller, runs=1, start=start, goal=goal,
                          max_steps=max_steps, record=True, guard=guard)
    s = world.start(start)
    g = world.goal(goal)
    sp = shortest_path(Obstacles.from_world(world), s[:2], g)
    metrics = path_metrics(runs, 0, sp)
    prof = motion_profile(runs.commands[0], runs.time_step)
    plt = nvp.pyplot()
    fig = plt.figure(figsize=(14, 6))
    ax = fig.add_subplot(1, 2, 1)
    nvp.draw_world(ax, world)
    nvp.draw_task(ax, s, g, sp, GOAL_TOLERANCE)
    result = "arrived" if metrics.arrived else "collision" if metrics.collided else "timeout"
    nvp.draw_trajectory(ax, runs.trajectories[0], "tab:blue",
                        f"{controller.name}: {metrics.p_a:.2f} m, {result}",
                        metrics.collided)
    ax.legend(fontsize=8)
    ax.set_title(f"{start} -> {goal}")
    panels = (("v", "v (m/s)"), ("a", "a (m/s²)"), ("omega", "ω (rad/s)"),
              ("alpha", "angular acc. (rad/s²)"))
    for k, (key, label) in enumerate(panels):
        a = fig.add_subplot(4, 2, 2 * k + 2)
        a.plot(prof["t"], prof[key], lw=1)
        a.set_ylabel(label, fontsize=8)
        a.grid(alpha=0.3)
        if k == 3:
            a.set_xlabel("t (s)")
    fig.suptitle(f"Fig. 11: navigation {start} -> {goal} in {world.name} ({controller.name})")
    fig.tight_layout()
    nvp.save(fig, path)
    rng = {k: [float(np.min(prof[k])), float(np.max(prof[k]))] for k in ("v", "a", "omega",
                                                                         "alpha")}
    return {"controller": controller.name, **metrics.as_dict(), "ranges": rng}


def _run(args: argparse.Namespace) -> int:
    if args.runs < 1 or args.max_steps < 1:
        raise CliError("--runs and --max-steps must be >= 1", 2)
    noise = sk.parse_noise(args.noise, "0,0.1,0.2")
    controllers, missing = sk.load_controllers(
        args.controllers, "table7",
        keep=(lambda c: isinstance(c, FuzzyController)) if args.noise_model == "inputs"
        else None, why_not="the inputs noise model needs the five inputs of a rule base")
    world = load_world(args.world)
    world.start(args.start)
    world.goal(args.goal)
    out = sk.output_dir(args)
    configs = list(sk.guards(args.no_safety).values())  # the guarded first, if any
    guard = configs[0]
    total = len(configs) * len(controllers) * len(noise) * args.runs
    bar = sk.progress(total, "table7", args.quiet)
    batches = measure_guards(world, controllers, noise, configs, runs=args.runs,
                             start=args.start, goal=args.goal, max_steps=args.max_steps,
                             seed=args.seed, noise_model=args.noise_model,
                             progress=lambda d: bar.update(d))
    bar.close(total)
    results, no_safety = batches[0], (batches[1] if len(batches) > 1 else None)
    f12 = plot_fig12(results, out / "table7_fig12.png")
    f11 = fig11(world, controllers[0], args.start, args.goal, args.max_steps,
                out / "table7_fig11.png", guard)
    params = {"runs": args.runs, "noise": noise, "world": args.world, "start": args.start,
              "goal": args.goal, "max_steps": args.max_steps, "seed": args.seed,
              "controllers": [c.name for c in controllers], "goal_tolerance_m": 0.2,
              "noise_model": args.noise_model, "no_safety": bool(args.no_safety)}
    data = {"results": results, "fig11": f11, "missing": missing,
            "guard": guard.describe(), "guard_parameters": guard_parameters(guard),
            "controller_provenance": sk.controller_provenance(controllers),
            "pictures": [f12.name, "table7_fig11.png"],
            "paper": {f"{k:.1f}": v for k, v in PAPER.items()}}
    if no_safety is not None:
        data["results_no_safety"] = no_safety
    md_text = markdown(results, missing, args.runs, args.world, args.start, args.goal,
                       args.max_steps, f11, args.noise_model, guard.describe(), no_safety)
    sk.finish(out, "table7", data, md_text, params)
    return 0
