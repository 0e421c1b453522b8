"""`fuzzy-avoid experiment table3`: breakpoints after on-line training (Table III).

The paper trains on-line (each pair: up to 20 iterations or J ≤ 1.389e-6) with GDRFPA and
reports, at the 8000th training pair, the breakpoints x_ri (Table III, cm) and the
ensemble square error ESE = 0.002335 (4.1°).  This experiment does the same on the given
bags (default: the demonstration bags shipped with the package), on the first
``--max-samples`` (8000) training pairs, and -- because a low ESE on the training history
is not the same as steering well -- also reports the RMS steering error on held-out blocks
of pairs (``--holdout``, 20 % by default) for the initial and the trained rule base.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.supervised import (
    Settings,
    ese_to_degrees,
    held_out_mask,
    steering_error_deg,
    train_online,
)
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments.common import markdown_table, write_results
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase
from fuzzy_avoid.progress import Progress

#: Table III as printed: x_ri in cm, rows i = 1..5, columns r = 1..7.
PAPER_TABLE3_CM = (
    (44.6, 50.0, 80.5, 94.5, 100.4, 172.5, 188.8),
    (56.4, 58.7, 105.8, 112.3, 117.1, 183.6, 194.2),
    (46.2, 50.3, 86.9, 99.6, 106.4, 180.5, 188.2),
    (43.1, 46.9, 88.4, 93.7, 100.3, 183.2, 190.0),
    (45.0, 49.3, 92.2, 98.5, 102.7, 182.9, 192.7),
)
PAPER_ESE = 0.002335
REPORT_ARGS = {"tiny": ["--max-samples", "1500"], "small": ["--max-samples", "4000"]}


def shipped_bags() -> list[Path]:
    """The demonstration bags shipped with the package: ``bags/`` of a checkout, or
    ``share/fuzzy_avoid/bags`` of an installation (directories with metadata.yaml or
    .mcap files, and bare .mcap files)."""
    here = Path(__file__).resolve().parents[2]
    for root in (here / "bags", Path(sys.prefix) / "share" / "fuzzy_avoid" / "bags"):
        if not root.is_dir():
            continue
        found = sorted(
            p for p in root.iterdir()
            if (p.is_dir() and ((p / "metadata.yaml").exists() or any(p.glob("*.mcap"))))
            or (p.is_file() and p.suffix == ".mcap")
        )
        if found:
            return found
    return []


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "table3",
        help="Table III: breakpoints after on-line supervised training, final ESE",
        description="On-line supervised training (GDRFPA by default) on the bags' first "
        "8000 training pairs; writes DIR/table3.md and DIR/table3.json (breakpoints beside "
        "the paper's Table III, final ESE beside 0.002335, held-out steering error before "
        "and after), DIR/table3.png (learning curve) and DIR/table3_rulebase.json.",
    )
    p.add_argument("bags", nargs="*", metavar="BAG",
                   help="demonstration bags (default: the shipped ones)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--init", default="paper-initial", metavar="FILE",
                   help="initial rule base (default paper-initial: Table II)")
    p.add_argument("--algorithm", choices=("gdrfpa", "gdr", "dr"), default="gdrfpa")
    p.add_argument("--eta", type=float, default=0.2)
    p.add_argument("--alpha", type=float, default=0.2)
    p.add_argument("--iterations", type=int, default=20, metavar="N",
                   help="at most N iterations per pair (default 20)")
    p.add_argument("--max-samples", type=int, default=8000, metavar="N",
                   help="train on the first N training pairs (default 8000, the paper's)")
    p.add_argument("--holdout", type=float, default=0.2, metavar="FRACTION",
                   help="fraction of pairs held out, in blocks of 50 (default 0.2)")
    p.add_argument("--seed", type=int, default=0, help="seed for the held-out blocks")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from fuzzy_avoid.plots.supervised import plot_learning_curve

    if args.max_samples < 1:
        raise CliError("--max-samples must be >= 1", 2)
    if not 0.0 <= args.holdout < 1.0:
        raise CliError("--holdout must be a fraction in [0, 1)", 2)
    try:
        settings = Settings(algorithm=args.algorithm, eta=args.eta, alpha=args.alpha,
                            max_iterations=args.iterations)
    except ValueError as exc:
        raise CliError(str(exc), 2) from None
    bags = [Path(b) for b in args.bags] or shipped_bags()
    if not bags:
        raise CliError("no bags given and no shipped demonstration bags found (bags/ of the "
                       "checkout or share/fuzzy_avoid/bags of the installation)")
    init = load_rulebase(args.init)
    pairs = read_pairs(bags)
    for warning in pairs.warnings:
        print(f"table3: warning: {warning}", file=sys.stderr)
    if len(pairs) == 0:
        raise CliError(f"no training pairs in the bags: {pairs.summary()}")
    held = held_out_mask(len(pairs), args.holdout, seed=args.seed, groups=pairs.source)
    train = np.flatnonzero(~held)[: args.max_samples]
    progress = Progress(len(train), "table3", enabled=not args.quiet)
    result = train_online(
        init, pairs.d[train], pairs.y2d[train], settings=settings, report_every=100,
        progress=lambda n, e: progress.update(n, ESE=e, error_deg=ese_to_degrees(e)),
    )
    progress.close(len(train), ESE=result.final_ese, error_deg=result.final_error_deg)
    held_out: dict[str, Any] | None = None
    if held.any():
        held_out = {
            "pairs": int(held.sum()),
            "initial_deg": steering_error_deg(init, pairs.d[held], pairs.y2d[held]),
            "trained_deg": steering_error_deg(result.rulebase, pairs.d[held], pairs.y2d[held]),
        }
    x_cm = (100.0 * np.asarray(result.rulebase.breakpoints)).T  # rows i, columns r
    params = {"bags": [str(b) for b in bags], "init": str(args.init),
              "algorithm": args.algorithm, "eta": args.eta, "alpha": args.alpha,
              "max_iterations": args.iterations, "max_samples": args.max_samples,
              "holdout": args.holdout, "seed": args.seed}
    rb_path = save_rulebase(
        result.rulebase.replace(provenance={
            "made_by": "fuzzy-avoid experiment table3", **params,
            "pairs_trained": len(train), "final_ese": result.final_ese,
        }),
        args.output / "table3_rulebase.json",
    )
    data = {
        "pairs_read": len(pairs), "pairs_summary": pairs.summary(), "skipped": pairs.skipped,
        "warnings": list(pairs.warnings), "pairs_trained": len(train),
        "breakpoints_cm": x_cm.round(2).tolist(),
        "breakpoints_m": np.asarray(result.rulebase.breakpoints).T.tolist(),
        "paper_table3_cm": [list(r) for r in PAPER_TABLE3_CM],
        "final_ese": result.final_ese, "final_error_deg": result.final_error_deg,
        "paper_ese": PAPER_ESE, "paper_error_deg": ese_to_degrees(PAPER_ESE),
        "held_out": held_out, "training": result.summary(),
        "learning_curve": {"pairs": result.ese_at.tolist(), "ese": result.ese.tolist()},
        "rulebase": str(rb_path),
    }
    head = ["i \\ r"] + [f"x{r}" for r in range(1, 8)]
    ours = [[f"d{i + 1}"] + [f"{v:.1f}" for v in x_cm[i]] for i in range(5)]
    paper = [[f"d{i + 1}"] + [f"{v:.1f}" for v in PAPER_TABLE3_CM[i]] for i in range(5)]
    md = [f"# Table III: breakpoints after on-line training ({len(train)} pairs)", "",
          f"{args.algorithm.upper()}, η = {args.eta:g}, α = {args.alpha:g}, up to "
          f"{args.iterations} iterations per pair, from `{args.init}`; bags: "
          f"{', '.join(b.name for b in bags)} ({pairs.summary()}).", "",
          "## Ours (cm)", "", markdown_table(head, ours),
          "", "## The paper's Table III (cm, 8000 pairs)", "", markdown_table(head, paper), "",
          "## Ensemble square error", "",
          markdown_table(["", "pairs", "ESE", "RMS steering error (deg)"], [
              ["ours", len(train), f"{result.final_ese:.6f}", f"{result.final_error_deg:.2f}"],
              ["paper", 8000, f"{PAPER_ESE:.6f}", f"{ese_to_degrees(PAPER_ESE):.2f}"],
          ])]
    if held_out:
        md += ["", f"## Held-out pairs ({held_out['pairs']}, blocks of 50, seed {args.seed})",
               "", markdown_table(["rule base", "RMS steering error (deg)"], [
                   [f"initial ({args.init})", f"{held_out['initial_deg']:.2f}"],
                   ["trained", f"{held_out['trained_deg']:.2f}"]])]
    md += ["", "![learning curve](table3.png)"]
    write_results(args.output, "table3", data, "\n".join(md), parameters=params)
    plot_learning_curve(
        args.output / "table3.png", result.ese_at, result.ese,
        title=f"on-line {args.algorithm.upper()} on {len(train)} pairs",
        held_out=({"initial": held_out["initial_deg"], "trained": held_out["trained_deg"]}
                  if held_out else None),
    )
    print(f"table3: {len(train)} pairs, final ESE {result.final_ese:.5f} "
          f"({result.final_error_deg:.2f} deg; paper {PAPER_ESE}); wrote "
          f"{args.output / 'table3.md'}", file=sys.stderr)
    return 0
