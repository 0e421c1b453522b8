"""`fuzzy-avoid train-sl`: supervised learning of a rule base from demonstration bags."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.coverage import rule_coverage
from fuzzy_avoid.core.supervised import (
    Settings,
    ese_to_degrees,
    held_out_mask,
    steering_error_deg,
    train_online,
)
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments.common import provenance
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase
from fuzzy_avoid.progress import Progress


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train-sl",
        help="learn breakpoints and steering centres from demonstration bags (§III-A/B, §V-A)",
        description="Supervised learning (the paper's coarse phase): reads (d, y2d) pairs from "
        "the bags (at each cmd_vel the latest reading of every sonar not older than 1.5 dT), "
        "then trains on-line -- each pair in turn, up to 20 iterations or until J <= 1.389e-6 "
        "-- with GDRFPA (default), GDR or DR, learning the breakpoints x_ri and the steering "
        "centres b_2j.  Writes the rule base (provenance: bags, algorithm, parameters, final "
        "ESE) and a learning-curve PNG beside it.",
    )
    p.add_argument("bags", nargs="+", metavar="BAG",
                   help="rosbag2 directories (MCAP or sqlite3) or .mcap files")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.json",
                   help="where to write the learned rule base")
    p.add_argument("--init", default="paper-initial", metavar="FILE",
                   help="initial rule base: a file, 'paper-initial' (default) or 'default'")
    p.add_argument("--algorithm", choices=("gdrfpa", "gdr", "dr"), default="gdrfpa",
                   help="descent rule (default gdrfpa)")
    p.add_argument("--eta", type=float, default=0.2, help="(initial) learning rate (default 0.2)")
    p.add_argument("--alpha", type=float, default=0.2,
                   help="(initial) momentum, unused by dr (default 0.2)")
    p.add_argument("--iterations", type=int, default=20, metavar="N",
                   help="at most N iterations per pair (default 20, the paper's)")
    p.add_argument("--centre-gain", type=float, default=None, metavar="K",
                   help="weight of the steering-centre step in the normalised descent "
                   "(default 3.29: eqs. 6b/7b read literally in SI units; 1: one eta for "
                   "all normalised parameters)")
    p.add_argument("--max-samples", type=int, default=None, metavar="N",
                   help="train on the first N training pairs only")
    p.add_argument("--holdout", type=float, default=0.0, metavar="FRACTION",
                   help="hold out this fraction of the pairs (blocks of 50 consecutive "
                   "pairs) and report their steering error before and after (default 0)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed for choosing the held-out blocks (default 0)")
    p.add_argument("--time-step", type=float, default=0.3, metavar="DT",
                   help="decision period dT of the recording, s (default 0.3)")
    p.add_argument("--report-every", type=int, default=100, metavar="K",
                   help="compute the exact ESE every K pairs (default 100)")
    p.add_argument("--png", default=None, metavar="PNG",
                   help="learning-curve picture (default: OUT with .png; 'none' to skip)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:

    if args.max_samples is not None and args.max_samples < 1:
        raise CliError("--max-samples must be >= 1", 2)
    if not 0.0 <= args.holdout < 1.0:
        raise CliError("--holdout must be a fraction in [0, 1)", 2)
    if args.report_every < 1:
        raise CliError("--report-every must be >= 1", 2)
    if args.output.suffix.lower() != ".json":
        raise CliError(f"{args.output}: the rule base is written as JSON: give OUT.json", 2)
    try:
        gain = {} if args.centre_gain is None else {"centre_gain": args.centre_gain}
        settings = Settings(algorithm=args.algorithm, eta=args.eta, alpha=args.alpha,
                            max_iterations=args.iterations, **gain)
    except ValueError as exc:
        raise CliError(str(exc), 2) from None
    init = load_rulebase(args.init)  # RuleBaseFileError names the file: before reading bags

    pairs = read_pairs(args.bags, time_step=args.time_step)
    for warning in pairs.warnings:
        print(f"train-sl: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        print(f"train-sl: {pairs.summary()}", file=sys.stderr)
    if len(pairs) == 0:
        raise CliError(f"no training pairs in the bags: {pairs.summary()}")
    held = held_out_mask(len(pairs), args.holdout, seed=args.seed, groups=pairs.source)
    train = np.flatnonzero(~held)
    if args.max_samples is not None:
        train = train[: args.max_samples]
    if len(train) == 0:
        raise CliError(f"no pairs left to train on ({len(pairs)} read, all held out)")
    d, y = pairs.d[train], pairs.y2d[train]

    progress = Progress(len(train), "train-sl", enabled=not args.quiet)

    def on_report(n: int, ese: float) -> None:
        progress.update(n, ESE=ese, error_deg=ese_to_degrees(ese))

    params = {
        "algorithm": args.algorithm, "eta": args.eta, "alpha": args.alpha,
        "max_iterations": args.iterations, "j_converged": settings.j_converged,
        "centre_gain": settings.centre_gain,
        "controller": {"e": settings.controller.e, "eta_span": settings.controller.eta_span,
                       "alpha_span": settings.controller.alpha_span},
        "time_step": args.time_step, "holdout": args.holdout, "seed": args.seed,
        "max_samples": args.max_samples,
    }
    result = train_online(init, d, y, settings=settings, report_every=args.report_every,
                          progress=on_report)
    progress.close(len(train), ESE=result.final_ese, error_deg=result.final_error_deg)

    held_out: dict[str, Any] | None = None
    if held.any():
        held_out = {
            "pairs": int(held.sum()),
            "before_deg": steering_error_deg(init, pairs.d[held], pairs.y2d[held]),
            "after_deg": steering_error_deg(result.rulebase, pairs.d[held], pairs.y2d[held]),
        }
    # which rules the demonstrations taught (the rest keep their initial steering)
    coverage = rule_coverage(result.rulebase, d)
    cov = {k: v for k, v in coverage.summary().items() if k != "uncovered_rules"}
    prov = provenance(params)
    made = {
        "made_by": "fuzzy-avoid train-sl (supervised learning, on-line scheme of §V-A)",
        "command": prov["command"],
        "fuzzy_avoid_version": prov["fuzzy_avoid_version"],
        "git_commit": prov["git_commit"],
        "date": prov["date"],
        "init": str(args.init),
        "init_provenance": dict(init.provenance),
        "bags": [str(b) for b in args.bags],
        "pairs_read": pairs.summary(),
        "pairs_trained": len(train),
        "parameters": params,
        "final_ese": result.final_ese,
        "final_error_deg": result.final_error_deg,
        "held_out": held_out,
        "rule_coverage": cov,
    }
    trained = result.rulebase.replace(provenance=made)
    out = save_rulebase(trained, args.output)

    png: Path | None = None
    if args.png != "none":
        png = Path(args.png) if args.png else args.output.with_suffix(".png")
        from fuzzy_avoid.plots.supervised import plot_learning_curve

        plot_learning_curve(
            png, result.ese_at, result.ese,
            title=f"train-sl {args.algorithm.upper()} on {len(train)} pairs "
            f"(eta {args.eta:g}, alpha {args.alpha:g}, <= {args.iterations} it/pair)",
            held_out=({"before": held_out["before_deg"], "after": held_out["after_deg"]}
                      if held_out else None),
        )
    summary = {
        "output": str(out), "png": str(png) if png else None,
        "pairs_read": len(pairs), "skipped": pairs.skipped, "clipped": pairs.clipped,
        "warnings": list(pairs.warnings), **result.summary(), "held_out": held_out,
        "rule_coverage": cov, "parameters": params,
        "learning_curve": {"pairs": result.ese_at.tolist(), "ese": result.ese.tolist()},
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        line = (f"wrote {out}: {len(train)} pairs, {args.algorithm}, final ESE "
                f"{result.final_ese:.4g} ({result.final_error_deg:.2f} deg), "
                f"{result.seconds:.1f} s")
        if held_out:
            line += (f"; held-out ({held_out['pairs']} pairs) steering error "
                     f"{held_out['before_deg']:.2f} -> {held_out['after_deg']:.2f} deg")
        print(line)
        if png is not None:
            print(f"wrote {png}: the learning curve (ESE over the pairs)")
        print(coverage.text())
    return 0
