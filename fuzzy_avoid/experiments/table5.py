"""`fuzzy-avoid experiment table5`: exploration strength under different tau (Table V).

§V-B.2: reinforcement learning in a 1 m wide corridor for 6000 learning steps, for tau in
{0, 0.2, 0.4, 0.6, 0.8, 1.0}, R runs each (the paper: 600).  Per run: collisions, SE_1 and
SE_2 (the sums over the 6000 steps of ||Δω_1|| and ||Δω_2||, Δω_m the change of the ASE
weights in one step).  All 6 R runs are stepped together in one batch simulator; each run
has its own tau, they share nothing but the initial rule base (runs differ by the small
random initial ACE weights and the SPG noise).

Units: the paper works in cm and cm/s.  With the printed eq. (16) the speed eligibility is
proportional to y'_1, so omega_1 -- and SE_1 -- scale with the speed unit: SE_1 in the
paper's units is 100 x SE_1 in SI (m/s).  The steering is in rad in both, SE_2 compares
directly.  Both are reported.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import _rl_common as rc
from fuzzy_avoid.experiments.common import markdown_table, write_results
from sim_node.world import load_world

TAUS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
#: Table V as printed (collisions; average SE_1 in cm/s-based units; average SE_2).
PAPER = {
    "collisions": (50, 42, 18, 13, 8, 5),
    "se1": (4229, 3600, 3125, 2678, 1721, 1656),
    "se2": (14.59, 9.53, 7.80, 7.11, 6.39, 5.98),
}
DEFAULT_RUNS = 100


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "table5",
        help="Table V: exploration strength (collisions, SE1, SE2) under different tau",
        description="Reinforcement learning in the 1 m corridor for each tau in "
        "{0, 0.2, ..., 1.0}, R runs each, 6000 steps per run; writes DIR/table5.md, "
        "DIR/table5.json and PNGs (reinforcement over learning, trajectories).",
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="R",
                   help=f"runs per tau (default {DEFAULT_RUNS}; the paper: 600)")
    p.add_argument("--steps", type=int, default=6000, help="learning steps per run (6000)")
    p.add_argument("--world", default="corridor", help="world (default corridor)")
    p.add_argument("--init", default="supervised",
                   help="initial rule base: 'supervised' (trained on the shipped bags, the "
                   "default), a file, 'default' or 'paper-initial'")
    p.add_argument("--eligibility", choices=("printed", "perturbation"), default="printed")
    p.add_argument("--psi", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:

    from fuzzy_avoid.plots.rl import plot_curves, plot_trajectory

    if args.runs < 1 or args.steps < 1:
        raise CliError("--runs and --steps must be >= 1", 2)
    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        if not args.quiet:
            print(f"table5: {text}", file=sys.stderr)

    init, init_desc = rc.resolve_init(args.init, out, log)
    world = load_world(args.world)
    params = RLParams(eligibility=args.eligibility, psi=args.psi)
    runs = args.runs
    taus = np.repeat(np.array(TAUS), runs)
    log(f"{len(taus)} runs ({runs} per tau) x {args.steps} steps in {world.name}")
    tr = rc.run_batch(init, world, n=len(taus), steps=args.steps, params=params,
                      seed=args.seed, taus=taus.tolist(), label="table5", quiet=args.quiet)

    coll = tr.learner.state.collisions + tr.pending
    se = tr.learner.state.se
    r = tr.trace.r.astype(float)
    quiet_from = rc.quiet_start(tr.trace.collided)
    tail = min(1000, args.steps)
    rows: list[list[object]] = []
    per_tau = []
    for k, tau in enumerate(TAUS):
        sel = slice(k * runs, (k + 1) * runs)
        c_m, c_s = rc.mean_sd(coll[sel])
        s1_m, s1_s = rc.mean_sd(se[sel, 0])
        s2_m, s2_s = rc.mean_sd(se[sel, 1])
        qs = quiet_from[sel]
        converged = float(np.mean([q is not None for q in qs]))
        per_tau.append({
            "tau": tau,
            "collisions": coll[sel].tolist(),
            "collisions_mean": c_m, "collisions_sd": c_s,
            "se1_si_mean": s1_m, "se1_si_sd": s1_s,
            "se1_paper_units_mean": 100 * s1_m, "se1_paper_units_sd": 100 * s1_s,
            "se2_mean": s2_m, "se2_sd": s2_s,
            "mean_r_last_steps": float(r[-tail:, sel].mean()),
            "collision_free_2000_fraction": converged,
            "paper": {key: PAPER[key][k] for key in PAPER},
        })
    rows.append(["collisions (ours)", *(rc.fmt_ms(p["collisions_mean"], p["collisions_sd"])
                                        for p in per_tau)])
    rows.append(["collisions (paper)", *PAPER["collisions"]])
    rows.append(["ave SE1 (ours, x100: paper units)",
                 *(rc.fmt_ms(p["se1_paper_units_mean"], p["se1_paper_units_sd"])
                   for p in per_tau)])
    rows.append(["ave SE1 (paper)", *PAPER["se1"]])
    rows.append(["ave SE2 (ours)", *(rc.fmt_ms(p["se2_mean"], p["se2_sd"]) for p in per_tau)])
    rows.append(["ave SE2 (paper)", *PAPER["se2"]])
    rows.append([f"mean r, last {tail} steps", *(f"{p['mean_r_last_steps']:.3f}"
                                                 for p in per_tau)])
    rows.append(["runs with 2000 collision-free steps",
                 *(f"{100 * p['collision_free_2000_fraction']:.0f}%" for p in per_tau)])
    headers = ["", *(f"τ={t:g}" for t in TAUS)]

    # reinforcement over learning (moving average, mean over the runs of each tau)
    width = max(1, min(200, args.steps // 20))
    kernel = np.ones(width) / width
    curves = {}
    for k, tau in enumerate(TAUS):
        mean_r = r[:, k * runs:(k + 1) * runs].mean(axis=1)
        curves[f"tau {tau:g}"] = np.convolve(mean_r, kernel, mode="valid")
    plot_curves(curves, out / "table5_reinforcement.png",
                title=f"External reinforcement over learning ({world.name}; mean of {runs} "
                f"runs, moving average of {width} steps)", xlabel="learning step",
                ylabel="r")
    pngs = ["table5_reinforcement.png"]
    for k in (0, len(TAUS) - 1):
        name = f"table5_trajectory_tau{TAUS[k]:g}.png"
        plot_trajectory(world, tr.trace.poses[:, k * runs], tr.trace.collided[:, k * runs],
                        out / name, title=f"Table V run 1 at tau {TAUS[k]:g} in {world.name}",
                        panels=2)
        pngs.append(name)

    md = [
        "# Table V: exploration strength under different τ",
        "",
        f"{runs} runs per τ (the paper: 600), {args.steps} learning steps each, world "
        f"`{world.name}`, initial rule base: {init_desc}; eq. (16) `{args.eligibility}`, "
        f"ψ = {args.psi:g}, other parameters Table IV.  Mean ± standard deviation over "
        f"the runs.  SE1 is shown ×100 (the paper's cm/s units; see the JSON for SI).",
        "",
        markdown_table(headers, rows),
        "Pictures: " + ", ".join(f"`{n}`" for n in pngs) + ".",
    ]
    data = {"per_tau": per_tau, "runs_per_tau": runs, "steps": args.steps,
            "world": world.name, "init": init_desc, "pngs": pngs}
    params_doc = {"runs": runs, "steps": args.steps, "world": args.world, "init": args.init,
                  "seed": args.seed, "rl_parameters": params.to_dict()}
    write_results(out, "table5", data, "\n".join(md), params_doc)
    if not args.quiet:
        print((out / "table5.md").read_text())
    return 0
