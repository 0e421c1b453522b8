"""`fuzzy-avoid experiment rl-variants`: the printed-equation choices of the RL phase.

Two decisions the paper leaves open (docs/design.md), measured rather than argued:

* **eq. (16)**: the eligibility with the applied action y' (as printed) or with the
  perturbation y' - y (the classic ASE form);
* **psi** of eq. (18) (no value in Table IV): 0.5, 1 (our default) and 2.

Each combination learns R runs of S steps in the same world from the same starts and
seed (mixed method: supervised start, SPG with tau = 0.25).  Measured during learning:
collisions (total and in the last quarter), SE_1 and SE_2, and what the SPG did (mean
sigma_2, share of steps with sigma > 0).  Measured on the result -- each learned rule base
replayed greedily (no perturbation, no learning) for 2000 steps from R *other* start poses
-- collisions, trapped runs (a small loop at the end, :func:`._rl_common.trapped`), mean
|y2| (a robot that spins in open space turns hard all the time) and mean speed.  "Learns
better" = fewer replay collisions, then fewer trapped replays, then fewer late learning
collisions.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.experiments import _rl_common as rc
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.common import markdown_table
from sim_node.world import load_world

ELIGIBILITIES = ("printed", "perturbation")
PSIS = (0.5, 1.0, 2.0)
REPLAY_STEPS = 2000
#: Budgets for `fuzzy-avoid report` (small: a few minutes; tiny: the demo's).
REPORT_ARGS = {
    "small": ["--runs", "2", "--steps", "6000", "--replay-steps", "1000"],
    "tiny": ["--runs", "1", "--steps", "1500", "--world", "corridor", "--replay-steps", "300"],
}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "rl-variants", aliases=["rl_variants"], run=_run,
        help="eq. 16 printed vs perturbation form, and the effect of psi (eq. 18)",
        description="Learn with each eq. (16) form and psi in {0.5, 1, 2}; compare learning "
        "and the learned behaviour; writes DIR/rl_variants.md and .json.",
    )
    p.add_argument("--runs", type=int, default=4, help="runs per variant (default 4)")
    p.add_argument("--steps", type=int, default=20000, help="steps per run (default 20000)")
    p.add_argument("--world", default="rl_arena")
    rc.add_learning_options(p, init_help="initial rule base (default: supervised on the "
                            "shipped bags)", replay_steps=REPLAY_STEPS)


def measure(setup: rc.Setup, world: Any, args: argparse.Namespace
            ) -> tuple[list[dict[str, Any]], list[list[object]], list[str]]:
    """Learn and replay every variant: the JSON entries, the table rows, the pictures."""
    from fuzzy_avoid.plots.rl import plot_trajectory

    starts = rc.start_poses(world, args.runs, args.seed)
    rng = np.random.default_rng(args.seed + 1)
    replay_starts = world.sample_free_poses(args.runs, rng, clearance=0.45)
    rows: list[list[object]] = []
    results: list[dict[str, Any]] = []
    pngs: list[str] = []
    for elig in ELIGIBILITIES:
        for psi in PSIS:
            params = RLParams(eligibility=elig, psi=psi, tau=args.tau)  # type: ignore[arg-type]
            label = f"{elig}, ψ={psi:g}"
            setup.log(f"{label}: {args.runs} runs x {args.steps} steps in {world.name}")
            tr, replay = rc.learn_and_replay(setup.init, world, params, args, starts=starts,
                                             replay_starts=replay_starts, label=label)
            entry, row = _figures(tr, replay, world, elig, psi, args)
            results.append(entry)
            rows.append(row)
            if psi == 1.0:
                name = f"rl_variants_{elig}.png"
                plot_trajectory(world, tr.trace.poses[:, 0], tr.trace.collided[:, 0],
                                setup.out / name,
                                title=f"eq. 16 {elig}, ψ = 1: run 1 in {world.name}")
                pngs.append(name)
    return results, rows, pngs


def _figures(tr: Any, replay: dict[str, Any], world: Any, elig: str, psi: float,
             args: argparse.Namespace) -> tuple[dict[str, Any], list[object]]:
    """The JSON entry and the table row of one variant."""
    quarter = max(1, args.steps // 4)
    hits = tr.trace.collided
    sigma2 = tr.trace.sigma[:, :, 1].astype(float)
    rep_hits = replay["contacts"]
    rep_trapped = rc.trapped(replay["poses"], world, window=args.replay_steps // 2)
    entry = {
        "eligibility": elig, "psi": psi,
        "collisions": hits.sum(axis=0).tolist(),
        "collisions_last_quarter": hits[-quarter:].sum(axis=0).tolist(),
        "se1": tr.learner.state.se[:, 0].tolist(),
        "se2": tr.learner.state.se[:, 1].tolist(),
        "mean_sigma2_deg": float(np.degrees(sigma2.mean())),
        "sigma_positive_fraction": float((sigma2 > 0).mean()),
        "replay_collisions": rep_hits.tolist(),
        "replay_trapped": rep_trapped,
        "replay_mean_abs_steer_deg": float(np.degrees(np.abs(replay["steer"]).mean())),
        "replay_mean_speed": float(replay["speed"].mean()),
    }
    c_m, c_s = rc.mean_sd(hits.sum(axis=0))
    l_m, l_s = rc.mean_sd(hits[-quarter:].sum(axis=0))
    row: list[object] = [
        elig, f"{psi:g}", rc.fmt_ms(c_m, c_s), rc.fmt_ms(l_m, l_s),
        f"{100 * float(np.mean(tr.learner.state.se[:, 0])):.4g}",
        f"{float(np.mean(tr.learner.state.se[:, 1])):.4g}",
        f"{entry['mean_sigma2_deg']:.2f}",
        f"{100 * entry['sigma_positive_fraction']:.0f}%",
        f"{float(rep_hits.mean()):.1f}", f"{sum(rep_trapped)}/{args.runs}",
        f"{entry['replay_mean_abs_steer_deg']:.1f}",
        f"{entry['replay_mean_speed']:.3f}",
    ]
    return entry, row


def verdict(results: list[dict[str, Any]]) -> tuple[str | None, str]:
    """Which eq. (16) form learned better, and the sentence that says so and why."""

    def total(elig: str, key: str) -> float:
        vals = [e[key] for e in results if e["eligibility"] == elig]
        return float(sum(sum(v) if isinstance(v, list) else v for v in vals))

    def mean_of(elig: str, key: str) -> float:
        return float(np.mean([e[key] for e in results if e["eligibility"] == elig]))

    a, b = ELIGIBILITIES
    measures = []
    for key, what in (("replay_collisions", "replay collisions"),
                      ("replay_trapped", "trapped replays"),
                      ("collisions_last_quarter", "collisions in the last quarter of learning")):
        ta, tb = total(a, key), total(b, key)
        # counts: a difference beyond 2 sqrt(sum) (about 95 % for Poisson counts) decides
        clear = abs(ta - tb) > 2.0 * math.sqrt(ta + tb) if ta + tb > 0 else False
        measures.append((what, ta, tb, clear))
    best = next(((a if ta < tb else b) for _w, ta, tb, clear in measures if clear), None)
    unclear = " (not a clear difference)"
    counts = "; ".join(f"{what}: {a} {ta:g}, {b} {tb:g}{'' if clear else unclear}"
                       for what, ta, tb, clear in measures)
    spin = (f"mean |y2| in replay: {a} {mean_of(a, 'replay_mean_abs_steer_deg'):.1f} deg, "
            f"{b} {mean_of(b, 'replay_mean_abs_steer_deg'):.1f} deg; replay speed {a} "
            f"{mean_of(a, 'replay_mean_speed'):.3f}, {b} {mean_of(b, 'replay_mean_speed'):.3f} m/s")
    text = (f"**{best}** learned better" if best else "no clear difference in collisions or "
            "trapping") + f" (totals over the three ψ and all runs -- {counts}; {spin})"
    return best, text


def markdown(rows: list[list[object]], pngs: list[str], verdict_text: str, world: str,
             init_desc: str, args: argparse.Namespace) -> str:
    """The report: one row per variant, the verdict, what ψ does."""
    headers = ["eq. 16", "ψ", "collisions", "collisions, last quarter", "SE1 (x100)", "SE2",
               "mean σ2 (deg)", "steps with σ>0", f"replay collisions ({args.replay_steps})",
               "replay trapped", "replay mean |y2| (deg)", "replay speed (m/s)"]
    md = [
        "# RL variants: eq. (16) form and ψ of eq. (18)",
        "",
        f"{args.runs} runs per variant, {args.steps} steps each in `{world}` from the "
        f"same starts (seed {args.seed}); initial rule base: {init_desc}; τ = {args.tau:g}, "
        f"other parameters Table IV.  Replay: each learned rule base driven greedily for "
        f"{args.replay_steps} steps from {args.runs} other random start poses.",
        "",
        markdown_table(headers, rows),
        f"Verdict from these numbers: {verdict_text}.",
        "",
        "ψ: σ_m = a_m (exp(-ψ r̂) - τ); r̂ is about 0 once the critic predicts well, so ψ "
        "sets how much harder the SPG explores after a bad surprise (r̂ < 0) and how "
        f"quickly it falls silent after a good one (e^-2ψ at r̂ = 2 is {math.exp(-1):.2f}, "
        f"{math.exp(-2):.2f}, {math.exp(-4):.2f} for ψ = 0.5, 1, 2).",
        "",
        "Pictures: " + ", ".join(f"`{n}`" for n in pngs) + ".",
    ]
    return "\n".join(md)


def _run(args: argparse.Namespace) -> int:
    setup = rc.setup(args, "rl-variants")
    world = load_world(args.world)
    results, rows, pngs = measure(setup, world, args)
    best, text = verdict(results)
    data = {"results": results, "verdict": text, "best_eligibility": best,
            "runs": args.runs, "steps": args.steps, "world": world.name,
            "init": setup.init_desc, "pngs": pngs}
    sk.finish(setup.out, "rl_variants", data,
              markdown(rows, pngs, text, world.name, setup.init_desc, args),
              {"runs": args.runs, "steps": args.steps, "world": args.world,
               "init": args.init, "tau": args.tau, "seed": args.seed},
              show="none" if args.quiet else "text")
    return 0
