"""`fuzzy-avoid experiment fig8`: the single-pair learning curves of §V-A (Fig. 8).

The pair d¹ = (43.7, 43.7, 156.2, 156.2, 76.2) cm, y2d¹ = -0.2094 rad, from the initial
parameters of Table II (b_2j evenly over ±30°, :func:`fuzzy_avoid.core.rulebase.paper_initial`),
trained by DR, GDR and GDRFPA until J ≤ 1.389e-6: at η = α = 0.2 (the figure; the paper
reports 13 / 27 / 53 iterations and 75.11 / 154.09 / 299.95 ms) and over the grid
η, α ∈ {0.05, 0.1, 0.2, 0.5} (the paper: "GDRFPA is not sensitive to the initial value
of η and α").  Times are wall-clock milliseconds of the descent alone on this machine,
the best of ``--repeats`` runs at η = α = 0.2 and one run per grid cell.

Fig. 5's scales are not in the text, so the experiment also shows the data they are
chosen from -- the error changes CE of the first iterations, the same for all three
algorithms (no momentum and no adaptation before the third error) -- and GDRFPA under the
chosen e (:data:`fuzzy_avoid.adaptation.E_DEFAULT`) beside the rejected ones, the paper's
printed 0.005 among them, and under other output spans u.  It reports what limits DR and
GDR: DR's count is fixed by its contraction per iteration (set by κ and the
normalisation), and momentum α can shorten a slowly contracting descent by at most a
factor 1 - α.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.adaptation import E_PAPER, AdaptationController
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
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.common import markdown_table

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
#: Fig. 5(a) half-ranges e measured beside the chosen one (0.005: the paper's printed e).
E_CANDIDATES = (0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2)
#: Fig. 5(b) half-ranges u of Δη and Δα measured beside the chosen one.
SPAN_CANDIDATES = (0.05, 0.1, 0.2, 0.4, 1.0)
#: ρ of eqs. (6b, 7b) with distances in cm and steering in degrees: (220 - 30)² / 60².
KAPPA_CM_DEG = (220.0 - 30.0) ** 2 / 60.0**2
#: Error changes of the first iterations reported as the data e is chosen from.
FIRST_ITERATIONS = 4
#: The variant measured beside the default centre-step weight.
VARIANT_CENTRE_GAIN = 1.0
REPORT_ARGS = {"tiny": ["--repeats", "1"], "small": ["--repeats", "3"]}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "fig8", run=_run,
        help="Fig. 8: iterations of DR, GDR and GDRFPA on one pair, and their sensitivity "
        "to eta and alpha",
        description="The single-pair run of §V-A for DR, GDR and GDRFPA at eta = alpha = "
        "0.2 and over eta, alpha in {0.05, 0.1, 0.2, 0.5}; writes DIR/fig8.json, "
        "DIR/fig8.md (beside the paper's 13/27/53 iterations and 75/154/300 ms) and "
        "DIR/fig8.png.",
    )
    p.add_argument("--repeats", type=int, default=5,
                   help="timing runs at eta = alpha = 0.2, best kept (default 5)")


def run_pair(algorithm: str, eta: float, alpha: float, *, repeats: int = 1,
             rates: bool = False, centre_gain: float | None = None,
             e: float | None = None, span: float | None = None) -> dict[str, Any]:
    """One descent on the Fig. 8 pair: iterations, convergence, best time, J curve.

    ``e`` and ``span`` replace the controller's Fig. 5 scales (CE/CCE half-range e, the
    Δη/Δα half-range u) for the measurements of rejected choices.
    """

    rb = paper_initial()
    d = np.array(D1_CM) / 100.0
    settings = Settings(algorithm=algorithm, eta=eta, alpha=alpha,  # type: ignore[arg-type]
                        max_iterations=MAX_ITERATIONS)
    if centre_gain is not None:
        settings = dataclasses.replace(settings, centre_gain=centre_gain)
    if e is not None or span is not None:
        base = settings.controller
        settings = dataclasses.replace(settings, controller=AdaptationController(
            e=base.e if e is None else e,
            eta_span=base.eta_span if span is None else span,
            alpha_span=base.alpha_span if span is None else span))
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


def first_errors(iterations: int = FIRST_ITERATIONS, eta: float = 0.2) -> list[float]:
    """Signed normalised errors E_0 .. E_iterations of DR at ``eta`` on the Fig. 8 pair.

    The first two updates of GDR and GDRFPA are DR's (no momentum before the second
    update, no adaptation before the third error), so E_0, E_1, E_2 -- and the first
    change CE_1 = E_1 - E_0 -- are the same for all three algorithms.
    """
    rb = paper_initial()
    d = np.array(D1_CM) / 100.0
    learner = Learner(rb.breakpoints, rb.steer, settings=Settings(algorithm="dr", eta=eta))
    out = []
    for _ in range(iterations + 1):
        out.append(float(learner.errors(d, Y2D1)[0]))
        learner.train_pair(d, Y2D1, max_iterations=1)
    return out


def contraction(j: list[float]) -> float:
    """Mean factor by which |E| shrinks per iteration over a run's J curve."""

    n = len(j) - 1
    return math.sqrt(j[-1] / j[0]) ** (1.0 / n) if n > 0 and j[0] > 0 else float("nan")


def _spread(values: list[int]) -> dict[str, float]:
    a = np.array(values, dtype=np.float64)
    return {"min": float(a.min()), "max": float(a.max()), "mean": float(a.mean()),
            "std": float(a.std()), "max_over_min": float(a.max() / max(a.min(), 1.0))}


def _grid_spread(centre_gain: float | None = None, e: float | None = None,
                 span: float | None = None, algorithm: str = "gdrfpa") -> dict[str, float]:
    """The spread of the iteration counts of ``algorithm`` over the η × α grid."""
    return _spread([run_pair(algorithm, eta, alpha, centre_gain=centre_gain, e=e,
                             span=span)["iterations"] for eta in GRID for alpha in GRID])


def _fig5_scales(ctl: AdaptationController) -> tuple[list[dict[str, Any]],
                                                   list[dict[str, Any]]]:
    """GDRFPA under the chosen and the rejected Fig. 5 scales: rows for e, rows for u."""
    scale_rows = []
    for e in sorted({*E_CANDIDATES, ctl.e}):
        ref = run_pair("gdrfpa", 0.2, 0.2, rates=True, e=e)
        scale_rows.append({"e": e, "chosen": e == ctl.e, "paper": e == E_PAPER,
                           "iterations": ref["iterations"], "converged": ref["converged"],
                           "eta_after_3": ref["eta_trace"][3] if len(ref["eta_trace"]) > 3
                           else None, "grid": _grid_spread(e=e)})
    span_rows = []
    for u in sorted({*SPAN_CANDIDATES, ctl.eta_span}):
        grid = _grid_spread(span=u)
        span_rows.append({"u": u, "chosen": u == ctl.eta_span,
                          "iterations": run_pair("gdrfpa", 0.2, 0.2, span=u)["iterations"],
                          "grid": grid})
    return scale_rows, span_rows


def measure(repeats: int) -> dict[str, Any]:
    """Every descent of the experiment; the JSON-able figures (see the module docstring)."""
    reference = {a: run_pair(a, 0.2, 0.2, repeats=repeats, rates=(a == "gdrfpa"))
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
    variant_runs = {a: run_pair(a, 0.2, 0.2, repeats=repeats, centre_gain=kappa)
                    for a in ORDER}
    variant_spread = {a: _grid_spread(centre_gain=kappa, algorithm=a) for a in ORDER}
    n = {a: reference[a]["iterations"] for a in ORDER}
    ctl = AdaptationController()
    # The data Fig. 5's e is chosen from, and the chosen scales beside the rejected ones.
    errors = first_errors()
    changes = [b - a for a, b in itertools.pairwise(errors)]
    scale_rows, span_rows = _fig5_scales(ctl)
    kappa_cm_deg = {a: run_pair(a, 0.2, 0.2, centre_gain=KAPPA_CM_DEG)["iterations"]
                    for a in ORDER}
    e_end = math.sqrt(2 * J_CONVERGED)
    limits = {
        "dr_contraction": contraction(reference["dr"]["j"]),
        "paper_dr_contraction": (e_end / abs(errors[0])) ** (1.0 / PAPER["dr"]["iterations"]),
        "gdr_over_dr": n["gdr"] / n["dr"],
        "paper_gdr_over_dr": PAPER["gdr"]["iterations"] / PAPER["dr"]["iterations"],
        "momentum_bound": 1.0 - 0.2,
        "kappa_cm_deg": {"centre_gain": KAPPA_CM_DEG, "iterations": kappa_cm_deg},
    }
    checks = {
        "gdrfpa_at_most_15": n["gdrfpa"] <= 15,
        "gdrfpa_fewer_than_gdr_fewer_than_dr": n["gdrfpa"] < n["gdr"] < n["dr"],
        "gdrfpa_varies_less_than_gdr": spread["gdrfpa"]["std"] < spread["gdr"]["std"],
        "gdrfpa_varies_least": spread["gdrfpa"]["std"] < min(spread["gdr"]["std"],
                                                             spread["dr"]["std"]),
        "all_converged": all(r["converged"] for a in ORDER for r in grid[a])
        and all(reference[a]["converged"] for a in ORDER),
    }
    return {
        "pair": {"d_cm": list(D1_CM), "d_m": [v / 100 for v in D1_CM], "y2d_rad": Y2D1},
        "initial": "paper_initial(): Table II breakpoints, b_2j evenly over [-0.5236, 0.5236] "
        "rad in rule order, b_1j = 0.15 m/s",
        "criterion_j": J_CONVERGED,
        "descent": {"normalised": True, "centre_gain": PAPER_LITERAL_CENTRE_GAIN,
                    "min_gap": MIN_GAP, "eta_bounds": ETA_BOUNDS,
                    "alpha_bounds": ALPHA_BOUNDS,
                    "controller": {"e": ctl.e, "eta_span": ctl.eta_span,
                                   "alpha_span": ctl.alpha_span},
                    "carry_rates": False},
        "first_errors": errors,
        "first_changes": changes,
        "fig5_scales": {"e": scale_rows, "u": span_rows, "e_rule": 2 * abs(changes[0])},
        "limits": limits,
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


def _iterations(data: dict[str, Any]) -> dict[str, int]:
    return {a: data["reference"][a]["iterations"] for a in ORDER}


def _md_scales(data: dict[str, Any]) -> list[str]:
    """Fig. 5's scales: the first errors, and GDRFPA under the chosen and rejected ones."""
    errors, changes = data["first_errors"], data["first_changes"]
    ctl = data["descent"]["controller"]
    scale_rows, span_rows = data["fig5_scales"]["e"], data["fig5_scales"]["u"]
    return [
        "## Fig. 5's scales, chosen from the data", "",
        "Fig. 5 (the membership functions of CE, CCE, Δη, Δα) is not in the text.  The "
        "data: the normalised error E = ȳ2 - ȳ2d of the first iterations at η = 0.2, the "
        "same for all three algorithms (no momentum and no adaptation before the third "
        "error):", "",
        markdown_table(["k", *(str(k) for k in range(len(errors)))],
                       [["E_k", *(f"{v:+.4f}" for v in errors)],
                        ["CE_k = E_k - E_(k-1)", "", *(f"{v:+.4f}" for v in changes)]]),
        "",
        f"The paper's e = {E_PAPER:g} (\"determined by the convergence criteria\", about "
        f"0.3°) makes the first change, {changes[0]:+.4f}, {abs(changes[0]) / E_PAPER:.1f} "
        "times e: Table I's NB and PB rows (\"big change: decrease η\") fire on every early "
        "iteration of a healthy descent and cuts η to its floor, the opposite of "
        "heuristic 1.  Chosen: e = twice the first change, so that it sits at the peak "
        f"of NS/PS (\"small\"): 2 × {abs(changes[0]):.4f} = {2 * abs(changes[0]):.3f}, "
        f"rounded to **e = {ctl['e']:g}**; Δη, Δα on ±u with **u = {ctl['eta_span']:g}** "
        "(one iteration moves η or α by at most u/2).  GDRFPA under the chosen and the "
        "rejected scales (iterations at η = α = 0.2; over the η × α grid):", "",
        markdown_table(["e", "iterations (paper 13)", "η after 3 iterations", "grid min",
                        "grid max", "grid std", ""],
                       [[f"{r['e']:g}", r["iterations"],
                         "" if r["eta_after_3"] is None else f"{r['eta_after_3']:.3f}",
                         f"{r['grid']['min']:.0f}", f"{r['grid']['max']:.0f}",
                         f"{r['grid']['std']:.1f}",
                         "chosen" if r["chosen"] else ("paper's printed e" if r["paper"]
                                                       else "rejected")]
                        for r in scale_rows]), "",
        markdown_table(["u (e chosen)", "iterations", "grid min", "grid max", "grid std",
                        ""],
                       [[f"{r['u']:g}", r["iterations"], f"{r['grid']['min']:.0f}",
                         f"{r['grid']['max']:.0f}", f"{r['grid']['std']:.1f}",
                         "chosen" if r["chosen"] else "rejected"] for r in span_rows]),
        "",
        "Why e = 0.005 is not kept although it is printed: it reads the early descent as "
        "big changes; larger e than the chosen one read every change as small, so η "
        "rises to its bound on every pair.  On-line (the shipped bags), η and α restart "
        "at every pair (`Settings.carry_rates` False): carried over, any e above 0.005 "
        "lets them grow from pair to pair (docs/design.md, Readings of the paper, has "
        "the held-out figures).", "",
    ]


def _md_limits(data: dict[str, Any]) -> list[str]:
    """What limits DR and GDR: DR's contraction, momentum's bound, the other κ."""
    n, limits = _iterations(data), data["limits"]
    kappa_cm_deg = limits["kappa_cm_deg"]["iterations"]
    return [
        "## What limits DR and GDR", "",
        f"- DR: {n['dr']} iterations (paper {PAPER['dr']['iterations']}).  Its count is "
        f"its contraction per iteration: |E| shrinks by {limits['dr_contraction']:.3f} "
        f"per iteration on average; the paper's {PAPER['dr']['iterations']} iterations "
        f"from the same |E_0| = {abs(data['first_errors'][0]):.4f} to the criterion imply "
        f"{limits['paper_dr_contraction']:.3f}.  The contraction is set by η, by the "
        "centre-step weight κ (eqs. 6b/7b read literally in SI, below) and by the "
        "normalisation of x and b, none of which the paper gives in full.",
        f"- GDR: {n['gdr']} iterations (paper {PAPER['gdr']['iterations']}).  Momentum α "
        "on a slowly contracting descent multiplies the step by at most 1/(1 - α), so "
        f"GDR/DR ≥ about 1 - α = {limits['momentum_bound']:.2f}: ours "
        f"{limits['gdr_over_dr']:.2f}, the paper's {limits['paper_gdr_over_dr']:.2f} is "
        "not reachable with α = 0.2 by momentum alone.",
        f"- Other κ: κ = 1 is slower (below); κ = {KAPPA_CM_DEG:.2f} (ρ with distances in "
        f"cm and steering in degrees, although the paper gives the steering in rad, "
        f"where ρ = 32 900 diverges) gives GDRFPA / GDR / DR "
        f"{kappa_cm_deg['gdrfpa']} / {kappa_cm_deg['gdr']} / {kappa_cm_deg['dr']}.  κ is "
        "also the on-line learner's; it stays the literal SI reading (κ = ρ = 3.29) "
        "rather than being tuned to this figure.", "",
    ]


def _md_grid(data: dict[str, Any]) -> list[str]:
    """The iteration counts over the η × α grid, per algorithm."""
    grid, spread = data["grid"], data["spread"]
    md = ["## Sensitivity to the initial η and α (iterations to the criterion)", ""]
    for a in ORDER:
        table = [[f"η = {eta:g}"] + [next(r["iterations"] for r in grid[a]
                                        if r["eta"] == eta and r["alpha"] == alpha)
                                   for alpha in GRID] for eta in GRID]
        md += [f"**{a.upper()}** (min {spread[a]['min']:.0f}, max {spread[a]['max']:.0f}, "
               f"std {spread[a]['std']:.1f})", "",
               markdown_table([""] + [f"α = {alpha:g}" for alpha in GRID], table), ""]
    return md


def _md_checks_variant(data: dict[str, Any]) -> list[str]:
    """The checks of the paper's claims, and the κ = 1 variant."""
    n, checks, spread = _iterations(data), data["checks"], data["spread"]
    variant = data["variant"]
    ordered = checks["gdrfpa_fewer_than_gdr_fewer_than_dr"]
    return [
        "## Checks", "",
        f"- GDRFPA ≤ 15 iterations at η = α = 0.2 (paper 13): "
        f"**{checks['gdrfpa_at_most_15']}** ({n['gdrfpa']})",
        f"- GDRFPA < GDR < DR at η = α = 0.2: **{ordered}** "
        f"({n['gdrfpa']} < {n['gdr']} < {n['dr']}; paper 13 < 27 < 53)",
        f"- GDRFPA's iteration count varies less over the grid than GDR's (std): "
        f"**{checks['gdrfpa_varies_less_than_gdr']}** ({spread['gdrfpa']['std']:.1f} vs "
        f"{spread['gdr']['std']:.1f})",
        f"- ... and less than DR's: **{checks['gdrfpa_varies_least']}** "
        f"({spread['dr']['std']:.1f})",
        f"- every run converged: **{checks['all_converged']}**", "",
        "## Variant: κ = 1 (one η for every normalised parameter)", "",
        f"Our default weights the normalised centre step by κ = "
        f"{data['descent']['centre_gain']:.3f}, eqs. (6b, 7b) read literally in SI units "
        f"(ρ on b_2j too, J in rad); the variant uses κ = {variant['centre_gain']:g} "
        "(`Settings.centre_gain`).", "",
        markdown_table(["algorithm", "iterations at η = α = 0.2", "paper",
                        "grid min", "grid max", "grid std"],
                       [[a.upper(), variant["reference"][a]["iterations"],
                         PAPER[a]["iterations"],
                         f"{variant['spread'][a]['min']:.0f}",
                         f"{variant['spread'][a]['max']:.0f}",
                         f"{variant['spread'][a]['std']:.1f}"] for a in ORDER]), "",
        "Our descent runs in normalised parameters (x̄, b̄ in [0, 1]; see "
        "`fuzzy_avoid.core.supervised`), with the breakpoints kept ordered and overlapping by "
        f"{MIN_GAP} of the range.  The paper does not give its gradients, its "
        "normalisation of b_2j, nor how the initial b_2j map to rules, so iteration "
        "counts are comparable in their order, not one to one.  Times: this machine, "
        "Python/numpy, descent only.",
    ]


def markdown(data: dict[str, Any], repeats: int) -> str:
    """The report: iterations and times beside the paper's, Fig. 5's scales, what limits
    DR and GDR, the grid, the checks and the κ = 1 variant."""
    n, reference = _iterations(data), data["reference"]
    rows = [[a.upper(), n[a], PAPER[a]["iterations"], f"{reference[a]['ms']:.2f}",
             PAPER[a]["ms"], f"{reference[a]['ms_per_iteration']:.3f}",
             round(1000 * PAPER[a]["ms"] / PAPER[a]["iterations"]) / 1000]
            for a in ORDER]
    md = ["# Fig. 8: learning on one pair (DR, GDR, GDRFPA)", "",
          f"Pair d¹ = {D1_CM} cm, y2d¹ = {Y2D1} rad; Table II initial parameters; "
          f"until J ≤ {J_CONVERGED}.  η = α = 0.2.", "",
          markdown_table(["algorithm", "iterations (ours)", "iterations (paper)",
                          f"ms (ours, best of {repeats})", "ms (paper)",
                          "ms/iteration (ours)", "ms/iteration (paper)"], rows),
          "", *_md_scales(data), *_md_limits(data), *_md_grid(data),
          *_md_checks_variant(data)]
    return "\n".join(md)


def _run(args: argparse.Namespace) -> int:
    from fuzzy_avoid.plots.supervised import plot_fig8

    if args.repeats < 1:
        raise CliError("--repeats must be >= 1", 2)
    out: Path = args.output
    data = measure(args.repeats)
    sk.finish(out, "fig8", data, markdown(data, args.repeats), {"repeats": args.repeats},
              show="none")
    curves = {a: data["reference"][a]["j"] for a in ORDER}
    grid_rows = {a: [(r["eta"], r["alpha"], r["iterations"]) for r in data["grid"][a]]
                 for a in ORDER}
    plot_fig8(out / "fig8.png", curves, grid_rows,
              paper={a: int(PAPER[a]["iterations"]) for a in ORDER})
    n = _iterations(data)
    print(f"fig8: iterations at eta = alpha = 0.2: GDRFPA {n['gdrfpa']}, GDR {n['gdr']}, "
          f"DR {n['dr']} (paper 13, 27, 53); wrote {out / 'fig8.md'}", file=sys.stderr)
    return 0
