"""`fuzzy-avoid experiment table5`: exploration strength under different tau (Table V).

§V-B.2: reinforcement learning in a 1 m wide corridor for 6000 learning steps, for tau in
{0, 0.2, 0.4, 0.6, 0.8, 1.0}, R runs each (the paper: 600; here 30 by default).  Per run:
collisions counted two ways -- physical contacts, and eq. (9) failures (entries into the
r = -1 zone, a contact from outside it included) -- and SE_1, SE_2 (the sums over the
6000 steps of ||Δω_1|| and ||Δω_2||, Δω_m the change of the ASE weights in one step).  All
6 R runs of one reading are stepped together in one batch simulator; each run has its own
tau, they share nothing but the initial rule base (runs differ by the small random initial
ACE weights and the SPG noise).

Readings.  Eq. (14) is measured both ways in the same report (see
:mod:`fuzzy_avoid.core.reinforcement` and docs/design.md): ``--critic`` names the
headline reading (default ``printed``: eq. 14 with the sign as printed, the paper taken
literally), and the other one (``gradient``, the learner's default) is measured beside
it.  Likewise ``--failure`` names what ends a trial (a contact, or also an eq. 9 zone
entry: ``zone``) and the other rule is measured beside it with the headline critic.
``--beside none`` measures the headline only (e.g. with ``--runs 600``).

Units: the paper works in cm and cm/s.  With the printed eq. (16) the speed eligibility is
proportional to y'_1, so omega_1 -- and SE_1 -- scale with the speed unit: SE_1 in the
paper's units is 100 x SE_1 in SI (m/s).  The steering is in rad in both, SE_2 compares
directly.  Both are reported.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.experiments import _rl_common as rc
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments._rl_common import spearman
from fuzzy_avoid.experiments.common import markdown_table
from sim_node.world import load_world

TAUS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
#: Table V as printed (collisions; average SE_1 in cm/s-based units; average SE_2).
PAPER = {
    "collisions": (50, 42, 18, 13, 8, 5),
    "se1": (4229, 3600, 3125, 2678, 1721, 1656),
    "se2": (14.59, 9.53, 7.80, 7.11, 6.39, 5.98),
}
DEFAULT_RUNS = 30
DEFAULT_CRITIC = "printed"
OTHER = {"printed": "gradient", "gradient": "printed", "contact": "zone", "zone": "contact"}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "table5", run=_run,
        help="Table V: exploration strength (collisions, SE1, SE2) under different tau",
        description="Reinforcement learning in the 1 m corridor for each tau in "
        "{0, 0.2, ..., 1.0}, R runs each, 6000 steps per run, under the headline reading of "
        "eq. (14) and, beside it, the other reading and the other trial-ending rule; "
        "collisions counted as contacts and as eq. (9) failures.  Writes DIR/table5.md, "
        "DIR/table5.json and PNGs (Table V as a picture, reinforcement over learning, "
        "trajectories).",
    )
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="R",
                   help=f"runs per tau (default {DEFAULT_RUNS}; the paper: 600)")
    p.add_argument("--steps", type=int, default=6000, help="learning steps per run (6000)")
    p.add_argument("--world", default="corridor", help="world (default corridor)")
    p.add_argument("--init", default="supervised",
                   help="initial rule base: 'supervised' (trained on the shipped bags, the "
                   "default), a file, 'default' or 'paper-initial'")
    p.add_argument("--critic", choices=("printed", "gradient"), default=DEFAULT_CRITIC,
                   help="the headline reading of eq. (14): as printed (default) or along "
                   "the slope of G (the learner's default)")
    p.add_argument("--failure", choices=("contact", "zone"), default="contact",
                   help="what ends a trial in the headline runs: a contact (default) or "
                   "also entering eq. (9)'s r = -1 zone")
    p.add_argument("--beside", choices=("both", "critic", "failure", "none"), default="both",
                   help="also measure the other critic reading and/or the other failure "
                   "rule (default both)")
    p.add_argument("--eligibility", choices=("printed", "perturbation"), default="printed")
    p.add_argument("--psi", type=float, default=1.0)
    sk.add_seed(p)
    sk.add_quiet(p)


def variants(critic: str, failure: str, beside: str) -> list[tuple[str, str]]:
    """(critic, failure) of the headline runs first, then those measured beside them."""
    out = [(critic, failure)]
    if beside in ("both", "critic"):
        out.append((OTHER[critic], failure))
    if beside in ("both", "failure"):
        out.append((critic, OTHER[failure]))
    return out


def label(critic: str, failure: str) -> str:
    """How a reading is named in the report."""
    end = "a contact" if failure == "contact" else "an eq. 9 failure"
    return f"eq. 14 {critic}, trial ends at {end}"


def trend(values: Sequence[float]) -> dict[str, float]:
    """How a per-tau series moves with tau: Spearman's rho and the tau = 1 / tau = 0 ratio."""

    first, last = float(values[0]), float(values[-1])
    return {"spearman_rho": spearman(TAUS, values),
            "ratio_tau1_tau0": last / first if first > 0 else float("nan")}


def per_tau(tr: Any, runs: int, tail: int) -> list[dict[str, Any]]:
    """Per-tau figures of one batch of 6 R runs (run k*R..(k+1)*R-1 has tau TAUS[k])."""
    coll = tr.collisions()
    fails = tr.failures()
    se = tr.learner.state.se
    r = tr.trace.r.astype(float)
    speed = tr.trace.actions[:, :, 0].astype(float)
    quiet_from = rc.quiet_start(tr.trace.ended)
    per_tau = []
    for k, tau in enumerate(TAUS):
        sel = slice(k * runs, (k + 1) * runs)
        c_m, c_s = rc.mean_sd(coll[sel].astype(float))
        f_m, f_s = rc.mean_sd(fails[sel].astype(float))
        s1_m, s1_s = rc.mean_sd(se[sel, 0])
        s2_m, s2_s = rc.mean_sd(se[sel, 1])
        qs = quiet_from[sel]
        per_tau.append({
            "tau": tau,
            "collisions": coll[sel].tolist(),
            "collisions_mean": c_m, "collisions_sd": c_s,
            "collisions_median": float(np.median(coll[sel])),
            "eq9_failures": fails[sel].tolist(),
            "eq9_failures_mean": f_m, "eq9_failures_sd": f_s,
            "se1_si_mean": s1_m, "se1_si_sd": s1_s,
            "se1_paper_units_mean": 100 * s1_m, "se1_paper_units_sd": 100 * s1_s,
            "se2_mean": s2_m, "se2_sd": s2_s,
            "mean_r_last_steps": float(r[-tail:, sel].mean()),
            "mean_speed": float(speed[:, sel].mean()),
            "failure_free_2000_fraction": float(np.mean([q is not None for q in qs])),
            "paper": {key: PAPER[key][k] for key in PAPER},
        })
    return per_tau


def _table(per_tau: list[dict[str, Any]], tail: int) -> str:
    rows: list[list[object]] = [
        ["collisions: contacts", *(rc.fmt_ms(p["collisions_mean"], p["collisions_sd"])
                                   for p in per_tau)],
        ["collisions: eq. (9) failures", *(rc.fmt_ms(p["eq9_failures_mean"],
                                                     p["eq9_failures_sd"]) for p in per_tau)],
        ["collisions (paper)", *PAPER["collisions"]],
        ["ave SE1 (×100: paper units)", *(rc.fmt_ms(p["se1_paper_units_mean"],
                                                    p["se1_paper_units_sd"]) for p in per_tau)],
        ["ave SE1 (paper)", *PAPER["se1"]],
        ["ave SE2", *(rc.fmt_ms(p["se2_mean"], p["se2_sd"]) for p in per_tau)],
        ["ave SE2 (paper)", *PAPER["se2"]],
        ["contacts: median", *(f"{p['collisions_median']:g}" for p in per_tau)],
        [f"mean r, last {tail} steps", *(f"{p['mean_r_last_steps']:.3f}" for p in per_tau)],
        ["mean applied speed (m/s)", *(f"{p['mean_speed']:.3f}" for p in per_tau)],
        ["runs with 2000 steps without a trial end",
         *(f"{100 * p['failure_free_2000_fraction']:.0f}%" for p in per_tau)],
    ]
    return markdown_table(["", *(f"τ={t:g}" for t in TAUS)], rows)


def measure(setup: rc.Setup, world: Any, args: argparse.Namespace
            ) -> tuple[list[dict[str, Any]], Any]:
    """Learn every reading (headline first) with 6 R runs in one batch: the figures per
    reading, and the headline's training (for its pictures)."""
    runs = args.runs
    taus = np.repeat(np.array(TAUS), runs).tolist()
    tail = min(1000, args.steps)
    results: list[dict[str, Any]] = []
    headline_tr = None
    for critic, failure in variants(args.critic, args.failure, args.beside):
        params = RLParams(eligibility=args.eligibility, psi=args.psi,
                          critic_update=critic, failure=failure)  # type: ignore[arg-type]
        setup.log(f"{label(critic, failure)}: {len(taus)} runs ({runs} per tau) x "
                  f"{args.steps} steps in {world.name}")
        tr = rc.run_batch(setup.init, world, n=len(taus), steps=args.steps, params=params,
                          seed=args.seed, taus=taus, label=f"table5 {critic}/{failure}",
                          quiet=args.quiet)
        figures = per_tau(tr, runs, tail)
        results.append({
            "critic_update": critic, "failure": failure, "label": label(critic, failure),
            "rl_parameters": params.to_dict(), "per_tau": figures,
            "trend": {
                "collisions": trend([p["collisions_mean"] for p in figures]),
                "eq9_failures": trend([p["eq9_failures_mean"] for p in figures]),
                "se1": trend([p["se1_si_mean"] for p in figures]),
                "se2": trend([p["se2_mean"] for p in figures]),
            },
        })
        if headline_tr is None:
            headline_tr = tr
    return results, headline_tr


def plots(results: list[dict[str, Any]], tr: Any, world: Any, out: Path,
          args: argparse.Namespace) -> list[str]:
    """Table V as a picture, the reinforcement over learning and two trajectories of the
    headline reading; returns the file names."""
    from fuzzy_avoid.plots.rl import plot_curves, plot_table5, plot_trajectory

    runs, head = args.runs, results[0]
    # reinforcement over learning (moving average, mean over the runs of each tau)
    width = max(1, min(200, args.steps // 20))
    kernel = np.ones(width) / width
    r = tr.trace.r.astype(float)
    curves = {f"tau {tau:g}": np.convolve(r[:, k * runs:(k + 1) * runs].mean(axis=1),
                                          kernel, mode="valid")
              for k, tau in enumerate(TAUS)}
    plot_curves(curves, out / "table5_reinforcement.png",
                title=f"External reinforcement over learning ({head['label']}; {world.name}; "
                f"mean of {runs} runs, moving average of {width} steps)",
                xlabel="learning step", ylabel="r")
    plot_table5(out / "table5.png", TAUS, PAPER,
                {res["label"]: res["per_tau"] for res in results},
                title=f"Table V: {runs} runs per τ, {args.steps} steps, {world.name}")
    pngs = ["table5.png", "table5_reinforcement.png"]
    for k in (0, len(TAUS) - 1):
        name = f"table5_trajectory_tau{TAUS[k]:g}.png"
        i = k * runs
        plot_trajectory(world, tr.trace.poses[:, i], tr.trace.collided[:, i],
                        out / name, failed=tr.trace.failed[:, i], panels=2,
                        title=f"Table V run 1 at tau {TAUS[k]:g} in {world.name} "
                        f"({head['label']})")
        pngs.append(name)
    return pngs


def markdown(results: list[dict[str, Any]], pngs: list[str], world: str, init_desc: str,
             args: argparse.Namespace) -> str:
    """The report: the headline reading's table, those beside it, the trends over τ."""
    head, tail = results[0], min(1000, args.steps)

    def t(x: dict[str, float]) -> str:
        return f"ρ = {x['spearman_rho']:+.2f}, τ=1/τ=0 = {x['ratio_tau1_tau0']:.2f}"

    md = [
        "# Table V: exploration strength under different τ",
        "",
        f"{args.runs} runs per τ (the paper: 600), {args.steps} learning steps each, world "
        f"`{world}`, initial rule base: {init_desc}; eq. (16) `{args.eligibility}`, "
        f"ψ = {args.psi:g}, seed {args.seed}, other parameters Table IV.  Mean ± standard "
        "deviation over the runs.  Collisions are counted two ways: physical contacts, "
        "and eq. (9) failures (entries into the r = -1 zone, min d_i < d_min + V_max ΔT; "
        "a contact from outside it counts too).  SE1 is shown ×100 (the paper's cm/s "
        "units; the JSON has SI).",
        "",
        f"## Headline: {head['label']}",
        "",
        "Eq. (14) " + ("as printed: v += β r̂ μ̄ with the decreasing G of eq. (13) -- "
                       "the paper's equations taken literally; the critic then moves away "
                       "from its TD target (docs/design.md, Reinforcement phase)."
                       if head["critic_update"] == "printed" else
                       "along the slope of G (v -= β r̂ μ̄): the critic moves toward its "
                       "TD target (the learner's default)."),
        "",
        _table(head["per_tau"], tail),
    ]
    for res in results[1:]:
        md += [f"## Beside it: {res['label']}", "", _table(res["per_tau"], tail)]
    md += ["## Trends over τ (Spearman ρ over the six τ; ratio of the τ = 1 and τ = 0 means)",
           "",
           markdown_table(["reading", "contacts", "eq. (9) failures", "SE1", "SE2"],
                          [[res["label"], t(res["trend"]["collisions"]),
                            t(res["trend"]["eq9_failures"]), t(res["trend"]["se1"]),
                            t(res["trend"]["se2"])] for res in results]),
           "Paper: collisions ρ = -1.00, τ=1/τ=0 = 0.10; SE1 0.39; SE2 0.41.",
           "",
           "Pictures: " + ", ".join(f"`{n}`" for n in pngs) + "."]
    return "\n".join(md)


def _run(args: argparse.Namespace) -> int:
    setup = rc.setup(args, "table5")
    world = load_world(args.world)
    results, headline_tr = measure(setup, world, args)
    pngs = plots(results, headline_tr, world, setup.out, args)
    data = {"readings": results, "headline": 0, "runs_per_tau": args.runs,
            "steps": args.steps, "world": world.name, "init": setup.init_desc, "pngs": pngs,
            "per_tau": results[0]["per_tau"]}
    params_doc = {"runs": args.runs, "steps": args.steps, "world": args.world,
                  "init": args.init, "seed": args.seed, "critic": args.critic,
                  "failure": args.failure, "beside": args.beside,
                  "eligibility": args.eligibility, "psi": args.psi}
    sk.finish(setup.out, "table5", data,
              markdown(results, pngs, world.name, setup.init_desc, args), params_doc,
              show="none" if args.quiet else "text")
    return 0
