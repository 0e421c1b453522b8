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
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.supervised import (
    Settings,
    ese_to_degrees,
    held_out_mask,
    steering_error_deg,
    train_online,
)
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import shipped
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.common import markdown_table
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase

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


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "table3", run=_run,
        help="Table III: breakpoints after on-line supervised training, final ESE",
        description="On-line supervised training (GDRFPA by default) on the bags' first "
        "8000 training pairs; writes DIR/table3.md and DIR/table3.json (breakpoints beside "
        "the paper's Table III, final ESE beside 0.002335, held-out steering error before "
        "and after), DIR/table3.png (learning curve) and DIR/table3_rulebase.json.",
    )
    p.add_argument("bags", nargs="*", metavar="BAG",
                   help="demonstration bags (default: the shipped ones)")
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
    sk.add_seed(p, "seed for the held-out blocks")
    sk.add_quiet(p)


def _run(args: argparse.Namespace) -> int:
    if args.max_samples < 1:
        raise CliError("--max-samples must be >= 1", 2)
    if not 0.0 <= args.holdout < 1.0:
        raise CliError("--holdout must be a fraction in [0, 1)", 2)
    try:
        settings = Settings(algorithm=args.algorithm, eta=args.eta, alpha=args.alpha,
                            max_iterations=args.iterations)
    except ValueError as exc:
        raise CliError(str(exc), 2) from None
    bags = [Path(b) for b in args.bags] or shipped.shipped_bags()
    if not bags:
        raise CliError("no bags given and no shipped demonstration bags found (bags/ of the "
                       "checkout or share/fuzzy_avoid/bags of the installation)")
    # The shipped bags by name: their place is the machine's, not the result's.
    params = {"bags": [str(b) for b in args.bags] or [f"shipped:{b.name}" for b in bags],
              "init": str(args.init),
              "algorithm": args.algorithm, "eta": args.eta, "alpha": args.alpha,
              "max_iterations": args.iterations, "max_samples": args.max_samples,
              "holdout": args.holdout, "seed": args.seed}
    data, result = measure(bags, load_rulebase(args.init), settings, params, args.output,
                           quiet=args.quiet)
    sk.finish(args.output, "table3", data, markdown(data, bags, params), params,
              show="none")
    plot(args.output / "table3.png", result, data, args.algorithm)
    print(f"table3: {data['pairs_trained']} pairs, final ESE {result.final_ese:.5f} "
          f"({result.final_error_deg:.2f} deg; paper {PAPER_ESE}); wrote "
          f"{args.output / 'table3.md'}", file=sys.stderr)
    return 0


def measure(bags: list[Path], init: RuleBase, settings: Settings, params: dict[str, Any],
            out: Path, *, quiet: bool = False) -> tuple[dict[str, Any], Any]:
    """Train on-line on the bags' first ``max_samples`` training pairs; the JSON-able
    figures (the trained rule base goes to ``out/table3_rulebase.json``) and the result."""
    pairs = read_pairs(bags)
    for warning in pairs.warnings:
        print(f"table3: warning: {warning}", file=sys.stderr)
    if len(pairs) == 0:
        raise CliError(f"no training pairs in the bags: {pairs.summary()}")
    held = held_out_mask(len(pairs), params["holdout"], seed=params["seed"],
                         groups=pairs.source)
    train = np.flatnonzero(~held)[: params["max_samples"]]
    bar = sk.progress(len(train), "table3", quiet)
    result = train_online(
        init, pairs.d[train], pairs.y2d[train], settings=settings, report_every=100,
        progress=lambda n, e: bar.update(n, ESE=e, error_deg=ese_to_degrees(e)),
    )
    bar.close(len(train), ESE=result.final_ese, error_deg=result.final_error_deg)
    held_out: dict[str, Any] | None = None
    if held.any():
        held_out = {
            "pairs": int(held.sum()),
            "initial_deg": steering_error_deg(init, pairs.d[held], pairs.y2d[held]),
            "trained_deg": steering_error_deg(result.rulebase, pairs.d[held], pairs.y2d[held]),
        }
    rb_path = save_rulebase(
        result.rulebase.replace(provenance={
            "made_by": "fuzzy-avoid experiment table3", **params,
            "pairs_trained": len(train), "final_ese": result.final_ese,
        }),
        out / "table3_rulebase.json",
    )
    data = {
        "pairs_read": len(pairs), "pairs_summary": pairs.summary(), "skipped": pairs.skipped,
        "warnings": list(pairs.warnings), "pairs_trained": len(train),
        "breakpoints_cm": (100.0 * np.asarray(result.rulebase.breakpoints)).T.round(2).tolist(),
        "breakpoints_m": np.asarray(result.rulebase.breakpoints).T.tolist(),
        "paper_table3_cm": [list(r) for r in PAPER_TABLE3_CM],
        "final_ese": result.final_ese, "final_error_deg": result.final_error_deg,
        "paper_ese": PAPER_ESE, "paper_error_deg": ese_to_degrees(PAPER_ESE),
        "held_out": held_out, "training": result.summary(),
        "learning_curve": {"pairs": result.ese_at.tolist(), "ese": result.ese.tolist()},
        "rulebase": str(rb_path),
    }
    return data, result


def markdown(data: dict[str, Any], bags: list[Path], params: dict[str, Any]) -> str:
    """The report: our breakpoints beside Table III, the ESE, the held-out error."""
    x_cm = (100.0 * np.asarray(data["breakpoints_m"]))  # rows i, columns r
    head = ["i \\ r"] + [f"x{r}" for r in range(1, 8)]
    ours = [[f"d{i + 1}"] + [f"{v:.1f}" for v in x_cm[i]] for i in range(5)]
    paper = [[f"d{i + 1}"] + [f"{v:.1f}" for v in PAPER_TABLE3_CM[i]] for i in range(5)]
    n, held_out = data["pairs_trained"], data["held_out"]
    md = [f"# Table III: breakpoints after on-line training ({n} pairs)", "",
          f"{params['algorithm'].upper()}, η = {params['eta']:g}, α = {params['alpha']:g}, "
          f"up to {params['max_iterations']} iterations per pair, from `{params['init']}`; "
          f"bags: {', '.join(b.name for b in bags)} ({data['pairs_summary']}).", "",
          "## Ours (cm)", "", markdown_table(head, ours),
          "", "## The paper's Table III (cm, 8000 pairs)", "", markdown_table(head, paper), "",
          "## Ensemble square error", "",
          markdown_table(["", "pairs", "ESE", "RMS steering error (deg)"], [
              ["ours", n, f"{data['final_ese']:.6f}", f"{data['final_error_deg']:.2f}"],
              ["paper", 8000, f"{PAPER_ESE:.6f}", f"{ese_to_degrees(PAPER_ESE):.2f}"],
          ])]
    if held_out:
        md += ["", f"## Held-out pairs ({held_out['pairs']}, blocks of 50, "
               f"seed {params['seed']})",
               "", markdown_table(["rule base", "RMS steering error (deg)"], [
                   [f"initial ({params['init']})", f"{held_out['initial_deg']:.2f}"],
                   ["trained", f"{held_out['trained_deg']:.2f}"]])]
    md += ["", "![learning curve](table3.png)"]
    return "\n".join(md)


def plot(path: Path, result: Any, data: dict[str, Any], algorithm: str) -> None:
    """The learning curve, with the held-out errors before and after."""
    from fuzzy_avoid.plots.supervised import plot_learning_curve

    held_out = data["held_out"]
    plot_learning_curve(
        path, result.ese_at, result.ese,
        title=f"on-line {algorithm.upper()} on {data['pairs_trained']} pairs",
        held_out=({"initial": held_out["initial_deg"], "trained": held_out["trained_deg"]}
                  if held_out else None),
    )
