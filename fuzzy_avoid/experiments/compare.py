"""`fuzzy-avoid experiment compare`: RL alone against the mixed method (§V-B.2, Figs. 9-10).

Two methods, the same worlds, start poses, seeds and budget:

* **RL alone** -- the original Sutton-Barto model as the paper ran it for Fig. 10: no SPG
  (the applied action is the recommended one) and no supervised start (the paper's
  initial rule base, Table II with evenly spread steering centres);
* **mixed** -- the proposed method: supervised start (the shipped bags) and the modified
  model with the SPG (Table IV, tau = 0.25);
* **mixed, eq. 9 failure** -- the same, but a trial also ends when the robot enters
  eq. (9)'s r = -1 zone (``failure="zone"``: backtracked as after a contact); left out
  with ``--no-zone``.

Both use eq. (16) as printed (with the perturbation form, RL alone could not learn at all:
without the SPG y' - y = 0).  Per world, R runs per method start from the same R poses (the
world's named starts, then random free poses from the seed).  Measured:

* collisions over learning (per quarter of the budget, and in total), counted as
  contacts and as eq. (9) failures (entries into the r = -1 zone);
* trapped runs: at the end, circulating in a small loop or going back and forth
  (:func:`fuzzy_avoid.experiments._rl_common.trapped`, over the final 2000 steps);
* steps until the first 2000 steps without a trial end (contact, or zone entry);
* a zigzag measure of the learned behaviour: each learned rule base replayed greedily (no
  perturbation, no learning) from the same starts; mean |Δy2| between steps (degrees) and
  the rate of left-right-left wiggles (changes > 2 deg alternating in sign), plus its
  collisions and mean speed.

Trajectory pictures of the first run of each method and world (like Figs. 9 and 10) and a
plot of the collisions over learning.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.experiments import _rl_common as rc
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.common import markdown_table
from sim_node.world import load_world

DEFAULT_WORLDS = ("rl_arena", "corridor")
DEFAULT_RUNS = 6
DEFAULT_STEPS = 20000
REPLAY_STEPS = 1000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "compare", run=_run,
        help="§V-B.2: RL alone (original Sutton-Barto) vs the mixed method",
        description="Reinforcement learning alone (no SPG, no supervised start) against the "
        "mixed method (supervised start + SPG), same worlds, starts, seeds and budget; writes "
        "DIR/compare.md, DIR/compare.json and trajectory PNGs.",
    )
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                   help=f"runs per method and world (default {DEFAULT_RUNS})")
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS,
                   help=f"learning steps per run (default {DEFAULT_STEPS})")
    p.add_argument("--worlds", default=",".join(DEFAULT_WORLDS),
                   help=f"comma-separated worlds (default {','.join(DEFAULT_WORLDS)})")
    p.add_argument("--no-zone", action="store_true",
                   help="leave out the mixed method with eq. (9) failures ending trials")
    rc.add_learning_options(p, init_help="the mixed method's initial rule base (default: "
                            "supervised on the shipped bags)",
                            tau_help="the mixed method's tau (0.25)", replay_steps=REPLAY_STEPS)


def methods(mixed_init: Any, mixed_desc: str, tau: float, zone: bool
            ) -> dict[str, tuple[Any, str, RLParams]]:
    """Method name -> (initial rule base, its description, learning parameters)."""
    out = {
        "RL alone": (paper_initial(), "paper initial (Table II)", RLParams(spg=False)),
        "mixed": (mixed_init, mixed_desc, RLParams(tau=tau)),
    }
    if zone:
        out["mixed, eq. 9 failure"] = (mixed_init, mixed_desc,
                                       RLParams(tau=tau, failure="zone"))
    return out


def measure(setup: rc.Setup, worlds: list[str], args: argparse.Namespace
            ) -> tuple[dict[str, Any], list[list[object]], list[str]]:
    """Learn and replay every method in every world: the results by ``method / world``,
    the table rows, and the pictures drawn."""
    from fuzzy_avoid.plots.rl import plot_curves

    results: dict[str, Any] = {}
    rows: list[list[object]] = []
    pngs: list[str] = []
    curves: dict[str, np.ndarray] = {}
    for wname in worlds:
        world = load_world(wname)
        starts = rc.start_poses(world, args.runs, args.seed)
        for mname, (init, init_desc, params) in methods(setup.init, setup.init_desc,
                                                        args.tau, not args.no_zone).items():
            setup.log(f"{mname} in {world.name}: {args.runs} runs x {args.steps} steps")
            tr, replay = rc.learn_and_replay(
                init, world, params, args, starts=starts, replay_starts=starts,
                label=f"{mname}/{world.name}")
            key = f"{mname} / {world.name}"
            results[key], row = _figures(tr, replay, world, mname, init_desc, params, args)
            rows.append(row)
            curves[key] = tr.trace.collided.cumsum(axis=0).mean(axis=1).astype(float)
            pngs.append(_picture(tr, world, mname, results[key]["trapped"][0], setup.out,
                                 args.steps))
    plot_curves(curves, setup.out / "compare_collisions.png",
                title="Collisions over learning (mean over runs)", xlabel="learning step",
                ylabel="cumulative collisions")
    pngs.append("compare_collisions.png")
    return results, rows, pngs


def _figures(tr: Any, replay: dict[str, Any], world: Any, mname: str, init_desc: str,
             params: RLParams, args: argparse.Namespace
             ) -> tuple[dict[str, object], list[object]]:
    """The JSON entry and the table row of one method in one world."""
    hits = tr.trace.collided
    fails = tr.failures()
    quarter = max(1, args.steps // 4)
    per_quarter = [hits[q * quarter:(q + 1) * quarter].sum(axis=0).tolist() for q in range(4)]
    total = hits.sum(axis=0)
    quiet_from = rc.quiet_start(tr.trace.ended)
    trapped = rc.trapped(tr.trace.poses, world)
    zz_mean, zz_flips = rc.zigzag(replay["steer"])
    reached = [q for q in quiet_from if q is not None]
    entry = {
        "method": mname, "world": world.name, "init": init_desc,
        "parameters": params.to_dict(),
        "collisions": total.tolist(),
        "eq9_failures": fails.tolist(),
        "collisions_per_quarter": per_quarter,
        "trapped": trapped,
        "steps_until_2000_collision_free": quiet_from,
        "replay_collisions": replay["contacts"].tolist(),
        "replay_mean_speed": replay["speed"].mean(axis=0).tolist(),
        "zigzag_mean_abs_dsteer_deg": zz_mean.tolist(),
        "zigzag_flip_rate": zz_flips.tolist(),
    }
    c_m, c_s = rc.mean_sd(total)
    f_m, f_s = rc.mean_sd(fails.astype(float))
    q_txt = " / ".join(f"{np.mean(q):.1f}" for q in per_quarter)
    reach_txt = (f"{len(reached)}/{args.runs}"
                 + (f", mean {np.mean(reached):.0f}" if reached else ""))
    z_m, z_s = rc.mean_sd(zz_mean)
    w_m, w_s = rc.mean_sd(100 * zz_flips)
    row = [world.name, mname, rc.fmt_ms(c_m, c_s), rc.fmt_ms(f_m, f_s), q_txt,
           f"{sum(trapped)}/{args.runs}", reach_txt,
           f"{float(np.mean(replay['contacts'])):.1f}",
           rc.fmt_ms(z_m, z_s), rc.fmt_ms(w_m, w_s), f"{float(np.mean(replay['speed'])):.3f}"]
    return entry, row


def _picture(tr: Any, world: Any, mname: str, trapped: bool, out: Path, steps: int) -> str:
    """The trajectory of run 1 (like Fig. 9 or 10); returns the file name."""
    from fuzzy_avoid.plots.rl import plot_trajectory

    hits = tr.trace.collided
    tag = {"mixed": "mixed", "RL alone": "rl_alone"}.get(mname, "mixed_zone")
    name = f"compare_{world.name}_{tag}.png"
    fig = "Fig. 10" if mname == "RL alone" else "Fig. 9"
    plot_trajectory(world, tr.trace.poses[:, 0], hits[:, 0], out / name,
                    failed=tr.trace.failed[:, 0],
                    title=f"{mname} in {world.name}, run 1 (like {fig}): "
                    f"{int(hits[:, 0].sum())} collisions in {steps} steps"
                    f"{', trapped at the end' if trapped else ''}")
    return name


def markdown(rows: list[list[object]], pngs: list[str], mixed_desc: str,
             args: argparse.Namespace) -> str:
    """The report: one row per method and world, and what the columns mean."""
    headers = ["world", "method", "contacts (mean ± sd)", "eq. (9) failures",
               "contacts per quarter of learning", "trapped at end",
               "reached 2000 steps without a trial end (at step)",
               f"replay collisions ({args.replay_steps} steps)", "zigzag: mean |Δy2| (deg)",
               "zigzag: wiggle rate (%)", "replay speed (m/s)"]
    md = [
        "# RL alone vs the mixed method (§V-B.2)",
        "",
        f"{args.runs} runs per method and world, {args.steps} learning steps each, the same "
        f"start poses and seed ({args.seed}) for both methods.  RL alone: no SPG, initial "
        f"rule base of Table II.  Mixed: {mixed_desc}, SPG with τ = {args.tau:g}"
        + ("" if args.no_zone else "; with eq. 9 failure: the same, a trial also ends at "
           "an entry into eq. (9)'s r = -1 zone (backtracked as after a contact)")
        + ".  Contacts are physical collisions; eq. (9) failures are entries into the zone "
        f"(a contact from outside it included).  Eq. (16) as printed for all.  Replay: each "
        f"learned rule base driven greedily for "
        f"{args.replay_steps} steps from the same starts.",
        "",
        markdown_table(headers, rows),
        f"Trapped: {rc.trapped_text()}.  Zigzag: steering changes > 2° that alternate in "
        "sign.",
        "",
        "Pictures: " + ", ".join(f"`{n}`" for n in pngs) + ".",
    ]
    return "\n".join(md)


def _run(args: argparse.Namespace) -> int:
    setup = rc.setup(args, "compare")
    worlds = [w.strip() for w in args.worlds.split(",") if w.strip()]
    results, rows, pngs = measure(setup, worlds, args)
    data = {"results": results, "runs": args.runs, "steps": args.steps, "worlds": worlds,
            "pngs": pngs}
    sk.finish(setup.out, "compare", data, markdown(rows, pngs, setup.init_desc, args),
              {"runs": args.runs, "steps": args.steps, "worlds": worlds,
               "init": args.init, "tau": args.tau, "seed": args.seed,
               "zone": not args.no_zone}, show="none" if args.quiet else "text")
    return 0
