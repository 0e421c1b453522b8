"""`fuzzy-avoid experiment fig8`: the single-pair learning curves of §V-A (Fig. 8).

The pair d¹ = (43.7, 43.7, 156.2, 156.2, 76.2) cm, y2d¹ = -0.2094 rad, from the initial
parameters of Table II (b_2j evenly over ±30°, :func:`fuzzy_avoid.core.rulebase.paper_initial`),
trained by DR, GDR and GDRFPA until J ≤ 1.389e-6: at η = α = 0.2 (the figure; the paper
reports 13 / 27 / 53 iterations and 75.11 / 154.09 / 299.95 ms) and over the grid
η, α ∈ {0.05, 0.1, 0.2, 0.5} (the paper: "GDRFPA is not sensitive to the initial value
of η and α").  Times are wall-clock milliseconds of the descent alone on this machine,
the best of ``--repeats`` runs at η = α = 0.2 and one run per grid cell.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.adaptation import AdaptationController
from fuzzy_avoid.core.constants import J_CONVERGED
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.core.supervised import (
    ALPHA_BOUNDS,
    ETA_BOUNDS,
    MIN_GAP,
    PAPER_LITERAL_CENTRE_GAIN,
    Learner,
    Settings,
)
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments.common import markdown_table, write_results

D1_CM = (43.7, 43.7, 156.2, 156.2, 76.2)
Y2D1 = -0.2094
GRID = (0.05, 0.1, 0.2, 0.5)
PAPER = {
    "gdrfpa": {"iterations": 13, "ms": 75.11},
    "gdr": {"iterations": 27, "ms": 154.09},
    "dr": {"iterations": 53, "ms": 299.95},
}
ORDER = ("gdrfpa", "gdr", "dr")
MAX_ITERATIONS = 20000
#: The variant measured beside the default centre-step weight.
VARIANT_CENTRE_GAIN = 1.0
REPORT_ARGS = {"tiny": ["--repeats", "1"], "small": ["--repeats", "3"]}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "fig8",
        help="Fig. 8: iterations of DR, GDR and GDRFPA on one pair, and their sensitivity "
        "to eta and alpha",
        description="The single-pair run of §V-A for DR, GDR and GDRFPA at eta = alpha = "
        "0.2 and over eta, alpha in {0.05, 0.1, 0.2, 0.5}; writes DIR/fig8.json, "
        "DIR/fig8.md (beside the paper's 13/27/53 iterations and 75/154/300 ms) and "
        "DIR/fig8.png.",
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    p.add_argument("--repeats", type=int, default=5,
                   help="timing runs at eta = alpha = 0.2, best kept (default 5)")
    p.set_defaults(func=_run)


def run_pair(algorithm: str, eta: float, alpha: float, *, repeats: int = 1,
             rates: bool = False, centre_gain: float | None = None) -> dict[str, Any]:
    """One descent on the Fig. 8 pair: iterations, convergence, best time, J curve."""

    rb = paper_initial()
    d = np.array(D1_CM) / 100.0
    settings = Settings(algorithm=algorithm, eta=eta, alpha=alpha,  # type: ignore[arg-type]
                        max_iterations=MAX_ITERATIONS)
    if centre_gain is not None:
        settings = dataclasses.replace(settings, centre_gain=centre_gain)
    best = float("inf")
    result = None
    for _ in range(max(1, repeats)):
        learner = Learner(rb.breakpoints, rb.steer, settings=settings)
        start = time.perf_counter()
        result = learner.train_pair(d, Y2D1, record_rates=rates)
        best = min(best, time.perf_counter() - start)
    assert result is not None
    out: dict[str, Any] = {
        "algorithm": algorithm, "eta": eta, "alpha": alpha,
        "iterations": result.iterations, "converged": result.converged,
        "ms": 1000.0 * best,
        "ms_per_iteration": 1000.0 * best / max(result.iterations, 1),
        "j": result.j,
    }
    if rates:
        out["eta_trace"] = result.eta
        out["alpha_trace"] = result.alpha
    return out


def _spread(values: list[int]) -> dict[str, float]:
    a = np.array(values, dtype=np.float64)
    return {"min": float(a.min()), "max": float(a.max()), "mean": float(a.mean()),
            "std": float(a.std()), "max_over_min": float(a.max() / max(a.min(), 1.0))}


def _run(args: argparse.Namespace) -> int:

    default_gain = PAPER_LITERAL_CENTRE_GAIN
    from fuzzy_avoid.plots.supervised import plot_fig8

    if args.repeats < 1:
        raise CliError("--repeats must be >= 1", 2)
    out: Path = args.output
    reference = {a: run_pair(a, 0.2, 0.2, repeats=args.repeats, rates=(a == "gdrfpa"))
                 for a in ORDER}
    grid: dict[str, list[dict[str, Any]]] = {a: [] for a in ORDER}
    for a in ORDER:
        for eta in GRID:
            for alpha in GRID:
                r = run_pair(a, eta, alpha)
                grid[a].append({k: r[k] for k in ("eta", "alpha", "iterations", "converged",
                                                  "ms")})
    spread = {a: _spread([r["iterations"] for r in grid[a]]) for a in ORDER}
    # The other choice of the centre-step weight: kappa = 1, one eta for all parameters.
    kappa = VARIANT_CENTRE_GAIN
    variant_runs = {a: run_pair(a, 0.2, 0.2, repeats=args.repeats, centre_gain=kappa)
               for a in ORDER}
    variant_spread = {
        a: _spread([run_pair(a, eta, alpha, centre_gain=kappa)["iterations"]
                    for eta in GRID for alpha in GRID])
        for a in ORDER
    }
    n = {a: reference[a]["iterations"] for a in ORDER}
    checks = {
        "gdrfpa_fewer_than_gdr_fewer_than_dr": n["gdrfpa"] < n["gdr"] < n["dr"],
        "gdrfpa_varies_less_than_gdr": spread["gdrfpa"]["std"] < spread["gdr"]["std"],
        "all_converged": all(r["converged"] for a in ORDER for r in grid[a])
        and all(reference[a]["converged"] for a in ORDER),
    }
    ctl = AdaptationController()
    data = {
        "pair": {"d_cm": list(D1_CM), "d_m": [v / 100 for v in D1_CM], "y2d_rad": Y2D1},
        "initial": "paper_initial(): Table II breakpoints, b_2j evenly over [-0.5236, 0.5236] "
        "rad in rule order, b_1j = 0.15 m/s",
        "criterion_j": J_CONVERGED,
        "descent": {"normalised": True, "centre_gain": default_gain, "min_gap": MIN_GAP,
                    "eta_bounds": ETA_BOUNDS,
                    "alpha_bounds": ALPHA_BOUNDS,
                    "controller": {"e": ctl.e, "eta_span": ctl.eta_span,
                                   "alpha_span": ctl.alpha_span}},
        "paper": PAPER,
        "reference": reference,
        "grid": grid,
        "spread": spread,
        "checks": checks,
        "variant": {
            "centre_gain": kappa,
            "reference": {a: {k: variant_runs[a][k] for k in ("iterations", "converged", "ms")}
                          for a in ORDER},
            "spread": variant_spread,
        },
    }
    rows = [[a.upper(), n[a], PAPER[a]["iterations"], f"{reference[a]['ms']:.2f}",
             PAPER[a]["ms"], f"{reference[a]['ms_per_iteration']:.3f}",
             round(1000 * PAPER[a]["ms"] / PAPER[a]["iterations"]) / 1000]
            for a in ORDER]
    md = ["# Fig. 8: learning on one pair (DR, GDR, GDRFPA)", "",
          f"Pair d¹ = {D1_CM} cm, y2d¹ = {Y2D1} rad; Table II initial parameters; "
          f"until J ≤ {J_CONVERGED}.  η = α = 0.2.", "",
          markdown_table(["algorithm", "iterations (ours)", "iterations (paper)",
                          f"ms (ours, best of {args.repeats})", "ms (paper)",
                          "ms/iteration (ours)", "ms/iteration (paper)"], rows),
          "", "## Sensitivity to the initial η and α (iterations to the criterion)", ""]
    for a in ORDER:
        table = [[f"η = {eta:g}"] + [next(r["iterations"] for r in grid[a]
                                        if r["eta"] == eta and r["alpha"] == alpha)
                                   for alpha in GRID] for eta in GRID]
        md += [f"**{a.upper()}** (min {spread[a]['min']:.0f}, max {spread[a]['max']:.0f}, "
               f"std {spread[a]['std']:.1f})", "",
               markdown_table([""] + [f"α = {alpha:g}" for alpha in GRID], table), ""]
    ordered = checks["gdrfpa_fewer_than_gdr_fewer_than_dr"]
    md += ["## Checks", "",
           f"- GDRFPA < GDR < DR at η = α = 0.2: **{ordered}** "
           f"({n['gdrfpa']} < {n['gdr']} < {n['dr']}; paper 13 < 27 < 53)",
           f"- GDRFPA's iteration count varies less over the grid than GDR's (std): "
           f"**{checks['gdrfpa_varies_less_than_gdr']}** ({spread['gdrfpa']['std']:.1f} vs "
           f"{spread['gdr']['std']:.1f})",
           f"- every run converged: **{checks['all_converged']}**", "",
           "## Variant: κ = 1 (one η for every normalised parameter)", "",
           f"Our default weights the normalised centre step by κ = {default_gain:.3f}, eqs. "
           "(6b, 7b) read literally in SI units (ρ on b_2j too, J in rad); the variant uses "
           f"κ = {kappa:g} (`Settings.centre_gain`).", "",
           markdown_table(["algorithm", "iterations at η = α = 0.2", "paper",
                           "grid min", "grid max", "grid std"],
                          [[a.upper(), variant_runs[a]["iterations"], PAPER[a]["iterations"],
                            f"{variant_spread[a]['min']:.0f}",
                            f"{variant_spread[a]['max']:.0f}",
                            f"{variant_spread[a]['std']:.1f}"] for a in ORDER]), "",
           "Our descent runs in normalised parameters (x̄, b̄ in [0, 1]; see "
           "`fuzzy_avoid.core.supervised`), with the breakpoints kept ordered and overlapping by "
           f"{MIN_GAP} of the range.  The paper does not give its gradients, its "
           "normalisation of b_2j, nor how the initial b_2j map to rules, so iteration "
           "counts are comparable in their order, not one to one.  Times: this machine, "
           "Python/numpy, descent only."]
    write_results(out, "fig8", data, "\n".join(md), parameters={"repeats": args.repeats})
    curves = {a: reference[a]["j"] for a in ORDER}
    grid_rows = {a: [(r["eta"], r["alpha"], r["iterations"]) for r in grid[a]] for a in ORDER}
    plot_fig8(out / "fig8.png", curves, grid_rows,
              paper={a: int(PAPER[a]["iterations"]) for a in ORDER})
    print(f"fig8: iterations at eta = alpha = 0.2: GDRFPA {n['gdrfpa']}, GDR {n['gdr']}, "
          f"DR {n['dr']} (paper 13, 27, 53); wrote {out / 'fig8.md'}", file=sys.stderr)
    return 0
