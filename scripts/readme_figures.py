#!/usr/bin/env python3
"""The README's result figures, generated from the experiments' JSON (`make figures`).

Every number in the README's "Results, as measured" and run-time table comes from a JSON
file under ``docs/results/`` (the experiment's own JSON, stripped of trajectories and other
bulk: :func:`strip`).  The README holds generated blocks between markers::

    <!-- figures:NAME -->
    ...generated text...
    <!-- /figures -->

and this script rewrites each block from the JSON (:data:`BLOCKS` says which block reads
which files).  Each block ends with the command, commit and date that made its numbers, so
the README says which budget every figure used.

    python scripts/readme_figures.py            # rewrite README.md's blocks
    python scripts/readme_figures.py --check    # exit 1 (with a diff) if they are stale
    python scripts/readme_figures.py --run [--budget tiny] [--only a,b]
        # run the experiments (at their defaults: the README's budgets; ``tiny``: the
        # report's tiny budgets) into build/results/, copy the stripped JSON to
        # docs/results/, then rewrite the README

``test/package/test_readme_figures.py`` checks that the README is what this makes from the
committed JSON.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
RESULTS = REPO / "docs" / "results"
BUILD = REPO / "build" / "results"

#: result name -> the `fuzzy-avoid` arguments that make it (without ``-o``), in run order.
EXPERIMENTS: dict[str, list[str]] = {
    "fig8": ["experiment", "fig8"],
    "table3": ["experiment", "table3"],
    "table5": ["experiment", "table5"],
    "compare": ["experiment", "compare"],
    "table6": ["experiment", "table6"],
    "table7": ["experiment", "table7"],
    "table7_inputs": ["experiment", "table7", "--noise-model", "inputs"],
    "generalize": ["experiment", "generalize"],
    "learning_curve": ["experiment", "learning-curve"],
    "rl_variants": ["experiment", "rl-variants"],  # no figure in the README: its cost only
}
#: The experiment module behind each result (its report budgets, its JSON's name).
MODULE = {name: argv[1].replace("-", "_") for name, argv in EXPERIMENTS.items()}
#: Keys a re-run cannot reproduce: measured times (fig8's "ms", the learner's "seconds")
#: and the provenance's date, commit, command (its output directory) and cost.
UNREPRODUCIBLE = frozenset({"ms", "ms_per_iteration", "seconds"})
UNREPRODUCIBLE_PROVENANCE = frozenset({"date", "git_commit", "command", "cost", "python",
                                       "machine", "fuzzy_avoid_version"})


def tiny_args(name: str) -> list[str]:
    """The arguments of `fuzzy-avoid report --budget tiny` for result ``name``."""
    from fuzzy_avoid.cli.report import _accepted_options, budget_args

    module = MODULE[name]
    return budget_args(module, "tiny", _accepted_options(module))


#: Keys dropped from the committed JSON (bulk no figure reads).
BULK = frozenset({"trajectory", "trajectories", "worst_runs", "shortest_path", "eta_trace",
                  "alpha_trace"})
#: What a controller's provenance keeps in the committed JSON.
KEEP_PROVENANCE = ("made_by", "command", "git_commit", "date")


# ------------------------------------------------------------------------------ helpers


def pct(x: float | None, digits: int = 1) -> str:
    return "n/a" if x is None or _nan(x) else f"{100 * x:.{digits}f} %"


def num(x: float | None, digits: int = 3) -> str:
    return "n/a" if x is None or _nan(x) else f"{x:.{digits}f}"


def _nan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


def signed(x: float | None, digits: int = 2) -> str:
    return "n/a" if x is None or _nan(x) else f"{x:+.{digits}f}"


def met(ok: bool) -> str:
    return "met" if ok else "**missed**"


def source_line(*results: tuple[str, Mapping[str, Any]]) -> str:
    """Where a block's numbers come from: file, command, commit, date (the budget)."""
    parts = []
    for name, data in results:
        prov = data.get("provenance", {})
        parts.append(f"`docs/results/{name}.json`: `{prov.get('command', '?')}` (commit "
                     f"{prov.get('git_commit') or 'unknown'}, {str(prov.get('date', '?'))[:10]})")
    return "_Numbers from " + "; ".join(parts) + "._"


def by_noise(rows: Sequence[Mapping[str, Any]]) -> dict[float, Mapping[str, Any]]:
    return {round(float(r["noise"]), 3): r for r in rows}


# ------------------------------------------------------------------------------ blocks


def block_generalize(r: Mapping[str, Mapping[str, Any]]) -> str:
    from fuzzy_avoid.experiments.generalize import TARGET_SPEED, TARGETS

    g = r["generalize"]
    params = g["provenance"]["parameters"]
    safe, paper = g["results"]["safe"], g["results"].get("paper", {})
    main = "default" if "default" in safe else next(iter(safe))
    noise = [float(n) for n in params["noise"]]
    head = f"| `{main}` | " + " | ".join(f"n = {n:g}" for n in noise) + " |"
    lines = [head, "|---|" + "---|" * len(noise)]
    s_rows, p_rows = by_noise(safe[main]), by_noise(paper.get(main, []))

    def cf(rows: dict[float, Mapping[str, Any]], n: float, target: float | None) -> str:
        row = rows.get(round(n, 3))
        if row is None:
            return "—"
        text = pct(row["collision_free"])
        return f"**{text}**" if target is not None and row["collision_free"] >= target else text

    st, pt = TARGETS["safe"], TARGETS["paper"]
    s_targets = " / ".join(f"≥ {100 * v:g} % at n = {k:g}" for k, v in st.items())
    lines.append("| guarded: collision-free runs (target " + s_targets + ") | "
                 + " | ".join(cf(s_rows, n, st.get(n)) for n in noise) + " |")
    lines.append(f"| guarded: mean speed (target ≥ {TARGET_SPEED:g} m/s), distance per run | "
                 + " | ".join(f"{num(s_rows[round(n, 3)]['mean_speed_m_per_s'])} m/s, "
                              f"{s_rows[round(n, 3)]['mean_distance_m']:.1f} m"
                              for n in noise) + " |")
    if p_rows:
        ok = all(p_rows[round(k, 3)]["collision_free"] >= v for k, v in pt.items()
                 if round(k, 3) in p_rows)
        p_targets = " / ".join(f"≥ {100 * v:g} % at n = {k:g}" for k, v in pt.items())
        lines.append(f"| unguarded: collision-free runs (target {p_targets}: {met(ok)}) | "
                     + " | ".join(cf(p_rows, n, None) for n in noise) + " |")
    text = [(f"{params['worlds']} generated worlds of the `{params['split']}` split, "
             f"{params['starts']} random starts each, {params['steps']} steps, no goal."), "",
            *lines, ""]
    others = [c for c in safe if c != main]
    if others:
        text.append("Guarded, collision-free runs at n = " + " / ".join(f"{n:g}" for n in noise)
                    + ": " + "; ".join(
                        f"`{c}` " + " / ".join(pct(by_noise(safe[c])[round(n, 3)]
                                                   ["collision_free"]) for n in noise)
                        + f" (at {num(by_noise(safe[c])[0.0]['mean_speed_m_per_s'], 2)} m/s)"
                        for c in others) + ".")
    if paper:
        text.append("Unguarded at n = 0: " + "; ".join(
            f"`{c}` {pct(by_noise(rows)[0.0]['collision_free'])} collision-free"
            for c, rows in paper.items() if 0.0 in by_noise(rows)) + ".")
        if 0.0 in s_rows and 0.0 in p_rows:
            text.append(f"The guard's cost in speed for `{main}` at n = 0: "
                        f"{num(s_rows[0.0]['mean_speed_m_per_s'])} m/s guarded against "
                        f"{num(p_rows[0.0]['mean_speed_m_per_s'])} m/s unguarded.")
    return "\n".join(text) + "\n\n" + source_line(("generalize", g))


def block_table6(r: Mapping[str, Mapping[str, Any]]) -> str:
    t = r["table6"]
    rows = t["rows"]
    hardest = max(rows, key=lambda row: row["obstacles"])

    def summary(key: str, name: str) -> str:
        res = [row[key][name] for row in rows if name in row.get(key, {})]
        arrived = [x for x in res if x["result"] == "arrived"]
        failed = Counter(x["result"] for x in res if x["result"] != "arrived")
        text = f"`{name}` {len(arrived)}/{len(res)} reached"
        if failed:
            text += " (" + ", ".join(f"{k} {what}{'s' * (k > 1)}"
                                     for what, k in sorted(failed.items())) + ")"
        h = hardest[key].get(name)
        if h is not None and h["result"] == "arrived":
            text += f", E_r {pct(h['E_r'])} on the {hardest['obstacles']}-obstacle course"
        if arrived:
            text += f", mean E_r {pct(sum(x['E_r'] for x in arrived) / len(arrived))}"
        return text

    def collisions(name: str) -> int:
        return sum(row["results_no_safety"][name]["result"] == "collision" for row in rows)

    names = list(rows[0]["results"])
    out = [f"Guarded (one run per course, no noise; paper's E_r on {hardest['obstacles']} "
           f"obstacles: 6.0 %): " + "; ".join(summary("results", n) for n in names) + "."]
    if "results_no_safety" in rows[0]:
        out.append("Unguarded: " + "; ".join(
            f"`{n}` collides on {collisions(n)} of {len(rows)} courses"
            for n in rows[0]["results_no_safety"]) + ".")
    return "\n".join(out) + "\n\n" + source_line(("table6", t))


def _table7_sentences(t: Mapping[str, Any], key: str, label: str,
                      skip: str | None = None) -> list[str]:
    res = {k: v for k, v in (t.get(key) or {}).items() if k != skip}
    if not res:
        return []
    worst_n = max(float(row["noise"]) for rows in res.values() for row in rows)
    out = []
    parts = []
    for name, rows in res.items():
        by = by_noise(rows)
        w, z = by[round(worst_n, 3)], by.get(0.0)
        text = (f"`{name}` SI {w['SI']:.3f} at n = {worst_n:g} ({w['collisions']} collisions, "
                f"{w['timeouts']} timeouts in {w['runs']} runs), SSI {num(w['SSI_rad'])} rad")
        if z is not None:
            text += f" (n = 0: SI {z['SI']:.3f}, SSI {num(z['SSI_rad'])} rad)"
        parts.append(text)
    out.append(f"{label}: " + "; ".join(parts) + ".")
    return out


def block_table7(r: Mapping[str, Mapping[str, Any]]) -> str:
    t = r["table7"]
    params = t["provenance"]["parameters"]
    res = t["results"]
    main = next(iter(res))
    by = by_noise(res[main])
    worst_n = max(by)
    w = by[worst_n]
    paper = t.get("paper", {})
    p0, pw = paper.get("0.0"), paper.get(f"{worst_n:.1f}")
    head = (f"lab_l4 {params.get('start', 's1')} → {params.get('goal', 'g1')}, "
            f"{params['runs']} runs per noise level, noise on every sonar reading "
            f"(σ = n·l). Guarded, `{main}`: SI "
            + ", ".join(f"{by[n]['SI']:.3f}" for n in sorted(by)) + " at n = "
            + ", ".join(f"{n:g}" for n in sorted(by))
            + f" (target ≥ 0.97 at n = {worst_n:g}: {met(w['SI'] >= 0.97)}"
            + (f"; paper {pw[2]:.3f}" if pw else "") + f"); SSI {num(by[min(by)]['SSI_rad'])} "
            f"rad at n = {min(by):g} and {num(w['SSI_rad'])} rad at n = {worst_n:g} "
            f"(target ≤ 0.06: {met(w['SSI_rad'] <= 0.06)}"
            + (f"; paper {p0[0]:.3f} → {pw[0]:.3f}" if p0 and pw else "") + ").")
    out = [head]
    out += _table7_sentences(t, "results", "Guarded, the others", skip=main)
    out += _table7_sentences(t, "results_no_safety", "Unguarded (the paper's method as published)")
    blocks = [("table7", t)]
    ti = r.get("table7_inputs")
    if ti:
        out.append("With the noise on the five inputs d_i of eq. (1) instead (`--noise-model "
                   "inputs`, σ = n·d_i, the same noise on the navigator's free-path distances; "
                   "the guard reads exact readings there):")
        out += _table7_sentences(ti, "results_no_safety", "unguarded")
        out += _table7_sentences(ti, "results", "guarded")
        blocks.append(("table7_inputs", ti))
    return "\n".join(out) + "\n\n" + source_line(*blocks)


def block_learning(r: Mapping[str, Mapping[str, Any]]) -> str:
    out = []
    blocks: list[tuple[str, Mapping[str, Any]]] = []
    f = r.get("fig8")
    if f:
        ref, paper = f["reference"], f["paper"]
        chosen = [s["e"] for s in f["fig5_scales"]["e"] if s.get("chosen")]
        out.append(
            "Fig. 8 at η = α = 0.2 (`experiment fig8`"
            + (f", Fig. 5's scale e = {chosen[0]:g} chosen from the data" if chosen else "")
            + "): " + ", ".join(f"{a.upper()} {ref[a]['iterations']}" for a in
                                ("gdrfpa", "gdr", "dr"))
            + " iterations (paper " + " / ".join(str(paper[a]["iterations"]) for a in
                                                  ("gdrfpa", "gdr", "dr")) + ").")
        blocks.append(("fig8", f))
    t3 = r.get("table3")
    if t3:
        h = t3.get("held_out") or {}
        text = f"Table III (`experiment table3`, {t3['pairs_trained']} training pairs): "
        if h:
            text += (f"the RMS steering error on {h['pairs']} held-out pairs falls from "
                     f"{h['initial_deg']:.1f}° (paper-initial) to {h['trained_deg']:.1f}°; ")
        text += f"final ESE {t3['final_ese']:.4f} (paper {t3['paper_ese']:.4f})."
        out.append(text)
        blocks.append(("table3", t3))
    t5 = r.get("table5")
    if t5:
        readings = t5["readings"]
        head = readings[t5.get("headline", 0)]
        per = head["per_tau"]
        rho = head["trend"]["collisions"]["spearman_rho"]
        out.append(
            f"Table V (`experiment table5`, {t5['runs_per_tau']} runs per τ × {t5['steps']} "
            f"steps, {t5['world']}, {head['label']}): contacts per run "
            + ", ".join(f"{p['collisions_mean']:.1f}" for p in per)
            + " for τ = " + ", ".join(f"{p['tau']:g}" for p in per) + " (paper "
            + ", ".join(str(p["paper"]["collisions"]) for p in per)
            + f"; Spearman ρ = {signed(rho)}), SE2 {per[0]['se2_mean']:.1f} → "
            f"{per[-1]['se2_mean']:.1f} (paper {per[0]['paper']['se2']:g} → "
            f"{per[-1]['paper']['se2']:g}).")
        for other in readings:
            if other is head:
                continue
            c = [p["collisions_mean"] for p in other["per_tau"]]
            out.append(f"With {other['label']}: contacts per run {min(c):.1f}–{max(c):.1f} "
                       f"(Spearman ρ = {signed(other['trend']['collisions']['spearman_rho'])}).")
        blocks.append(("table5", t5))
    cmp = r.get("compare")
    if cmp:
        from statistics import mean, stdev

        def ms(values: Sequence[float]) -> str:
            sd = stdev(values) if len(values) > 1 else 0.0
            return f"{mean(values):.3g} ± {sd:.2g}"

        parts = [f"{res['method']} in `{res['world']}` {ms(res['collisions'])}"
                 for res in cmp["results"].values()]
        out.append(f"RL alone against the mixed method (`experiment compare`, {cmp['runs']} × "
                   f"{cmp['steps']} steps), contacts per run: " + "; ".join(parts) + ".")
        blocks.append(("compare", cmp))
    return "\n".join(out) + "\n\n" + source_line(*blocks)


def block_learning_curve(r: Mapping[str, Mapping[str, Any]]) -> str:
    lc = r["learning_curve"]
    params = lc["provenance"]["parameters"]
    lines = [f"Each variant trained from each start, its current rule base measured alone "
             f"(unguarded, no goal) from {params['starts']} random starts in each of "
             f"{params['worlds']} held-out `tune` worlds, {params['eval_steps']} steps per run, "
             f"seed {params['seed']}.", "",
             "| variant | from | collision-free at step 0 | at the last step | lowest on the "
             "way | mean speed at the last step |", "|---|---|---|---|---|---|"]
    for res in lc["results"]:
        rows = res["rows"]
        first, last = rows[0], rows[-1]
        lowest = min(rows[1:] or rows, key=lambda row: row["alone"]["collision_free"])
        lines.append(f"| `{res['variant']}` | `{res['start']}` | "
                     f"{pct(first['alone']['collision_free'])} | "
                     f"{pct(last['alone']['collision_free'])} (step {last['step']}) | "
                     f"{pct(lowest['alone']['collision_free'])} (step {lowest['step']}) | "
                     f"{num(last['alone']['mean_speed'])} m/s |")
    return "\n".join(lines) + "\n\n" + source_line(("learning_curve", lc))


def block_runtimes(r: Mapping[str, Mapping[str, Any]]) -> str:
    lines = ["| result | command | CPU time (user + sys) | wall time | load |",
             "|---|---|---|---|---|"]
    for name in EXPERIMENTS:
        data = r.get(name)
        if data is None:
            continue
        prov = data["provenance"]
        cost = prov.get("cost") or {}
        cpu, wall, load = cost.get("cpu_s"), cost.get("wall_s"), cost.get("load")
        lines.append(f"| {name} | `{prov.get('command', '?')}` | "
                     + (f"{cpu:.0f} s" if cpu is not None else "n/a") + " | "
                     + (f"{wall:.0f} s" if wall is not None else "n/a") + " | "
                     + (f"{load:.1f}" if load is not None else "n/a") + " |")
    cpus = [(r[n]["provenance"].get("cost") or {}).get("cpu_s") for n in EXPERIMENTS if n in r]
    if cpus and all(c is not None for c in cpus):
        lines.append(f"| all | `python scripts/readme_figures.py --run` (this budget) | "
                     f"{sum(float(c) for c in cpus if c is not None):.0f} s | | |")
    return "\n".join(lines)


#: Block name -> (the result files it reads, the function that writes it).
BLOCKS: dict[str, tuple[tuple[str, ...], Callable[[Mapping[str, Mapping[str, Any]]], str]]] = {
    "generalize": (("generalize",), block_generalize),
    "table6": (("table6",), block_table6),
    "table7": (("table7", "table7_inputs"), block_table7),
    "learning": (("fig8", "table3", "table5", "compare"), block_learning),
    "learning_curve": (("learning_curve",), block_learning_curve),
    "runtimes": (tuple(EXPERIMENTS), block_runtimes),
}

MARK = re.compile(r"(<!-- figures:(?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)(<!-- /figures -->)",
                  re.S)


# ------------------------------------------------------------------------------ files


def load_results(root: Path = RESULTS) -> dict[str, dict[str, Any]]:
    return {p.stem: json.loads(p.read_text()) for p in sorted(root.glob("*.json"))}


def render(readme: str, results: Mapping[str, Mapping[str, Any]]) -> str:
    """``readme`` with every generated block rewritten from ``results``."""
    seen = set()

    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in BLOCKS:
            raise SystemExit(f"README.md: unknown figures block {name!r} (have: "
                             f"{', '.join(BLOCKS)})")
        seen.add(name)
        files, make = BLOCKS[name]
        have = {f: results[f] for f in files if f in results}
        if not have:
            raise SystemExit(f"README.md block {name!r}: none of {', '.join(files)} in "
                             f"docs/results/")
        return m.group(1) + make(have).rstrip() + "\n" + m.group(4)

    out = MARK.sub(one, readme)
    missing = set(BLOCKS) - seen
    if missing:
        raise SystemExit(f"README.md has no figures block for {', '.join(sorted(missing))}")
    return out


def strip(data: Any) -> Any:
    """The JSON without bulk (:data:`BULK`) and with short controller provenance."""
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            if k in BULK:
                continue
            if k == "controller_provenance" and isinstance(v, dict):
                out[k] = {c: {f: p.get(f) for f in KEEP_PROVENANCE if f in p}
                          for c, p in v.items()}
                continue
            out[k] = strip(v)
        return out
    if isinstance(data, list):
        return [strip(v) for v in data]
    return data


def plain_loops() -> dict[str, str]:
    """The environment for numpy's plain loops, not its SIMD ones: a SIMD complex product
    rounds its last bit by where the arrays lie in memory (docs/design.md, "The
    simulator"), so without this two runs of one command differ in last bits and, where a
    trajectory passes a threshold there, in a figure.  With it, a command and its seed
    give the same JSON.  Every feature this numpy dispatches to is turned off, in the
    names of this numpy (1.x: AVX2, FMA3, ...; 2.4 on: X86_V3, X86_V4, ...; a name the
    build does not know is ignored, with an ImportWarning)."""
    import importlib

    umath = importlib.import_module("numpy._core._multiarray_umath")
    return {"NPY_DISABLE_CPU_FEATURES": " ".join(umath.__cpu_dispatch__)}


def _experiment(argv: Sequence[str]) -> None:
    print("$ fuzzy-avoid " + shlex.join(argv), flush=True)
    subprocess.run([sys.executable, "-m", "fuzzy_avoid", *argv], cwd=REPO, check=True,
                   env={**os.environ, **plain_loops()})


def _last_cost(name: str, argv: Sequence[str]) -> float | None:
    """CPU seconds of the committed result ``name`` if the same command made it."""
    path = RESULTS / f"{name}.json"
    if not path.is_file():
        return None
    prov = json.loads(path.read_text()).get("provenance", {})
    if shlex.split(prov.get("command", ""))[1:] != list(argv):
        return None
    cpu = (prov.get("cost") or {}).get("cpu_s")
    return float(cpu) if cpu is not None else None


def run(names: Sequence[str], budget: str,
        overrides: Mapping[str, Sequence[str]] | None = None) -> None:
    """Run the experiments ``names`` into build/results/NAME and copy their stripped JSON."""
    from fuzzy_avoid.progress import format_duration

    argvs = {}
    for name in names:
        extra = (overrides or {}).get(name)
        if extra is None:
            extra = tiny_args(name) if budget == "tiny" else []
        argvs[name] = [*EXPERIMENTS[name], "-o", str((BUILD / name).relative_to(REPO)), *extra]
    # What each command cost when the committed result was made by the same command: the
    # estimate of the rest, before the experiment's own progress line takes over.
    last = {name: _last_cost(name, argv) for name, argv in argvs.items()}
    made = {}
    t0 = time.monotonic()
    for k, name in enumerate(names, 1):
        rest = [last[n] for n in names[k - 1:]]
        known = sum(c for c in rest if c is not None)
        mine = last[name]
        print(f"[{k}/{len(names)}] {name}: "
              + (f"last run {format_duration(mine)} CPU" if mine is not None
                 else "no committed run of this command")
              + f"; the rest about {format_duration(known)} CPU"
              + (f" and {sum(c is None for c in rest)} not run before" if None in rest else "")
              + f" ({format_duration(time.monotonic() - t0)} so far)", flush=True)
        _experiment(argvs[name])
        out = BUILD / name
        made[name] = json.loads((out / f"{MODULE[name]}.json").read_text())
    # Into docs/results/ only now: a file written there earlier would mark the tree dirty
    # in the provenance of every later run.
    RESULTS.mkdir(parents=True, exist_ok=True)
    for name, data in made.items():
        (RESULTS / f"{name}.json").write_text(json.dumps(strip(data), indent=1) + "\n")


def differences(old: Any, new: Any, where: str = "") -> list[str]:
    """Where ``new`` differs from ``old``, leaving out what no re-run can reproduce
    (:data:`UNREPRODUCIBLE`: measured times; the provenance's date, commit, cost...)."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in sorted(set(old) | set(new)):
            if k in UNREPRODUCIBLE or (where.endswith("provenance")
                                        and k in UNREPRODUCIBLE_PROVENANCE):
                continue
            if k not in old or k not in new:
                out.append(f"{where}.{k}: only in the {'re-run' if k in new else 'committed'}")
            else:
                out += differences(old[k], new[k], f"{where}.{k}")
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{where}: {len(old)} items committed, {len(new)} re-run"]
        return [d for i, (a, b) in enumerate(zip(old, new, strict=True)) for d in
                differences(a, b, f"{where}[{i}]")]
    if old == new or (_nan(old) and _nan(new)):
        return []
    return [f"{where}: committed {old!r}, re-run {new!r}"]


def reproduce(names: Sequence[str], root: Path = RESULTS) -> dict[str, list[str]]:
    """Re-run each committed result's own command (its budget, its seed, its output
    directory under build/); returns, per result, where the re-run's JSON differs."""
    found: dict[str, list[str]] = {}
    for name in names:
        path = root / f"{name}.json"
        if not path.is_file():
            continue
        old = json.loads(path.read_text())
        argv = shlex.split(old["provenance"]["command"])[1:]
        # The committed command as it stands, its output directory included: results name
        # the files they wrote.
        out = REPO / argv[argv.index("-o" if "-o" in argv else "--output") + 1]
        _experiment(argv)
        new = strip(json.loads((out / f"{MODULE[name]}.json").read_text()))
        found[name] = differences(old, new, name)
    return found


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md is stale")
    ap.add_argument("--run", action="store_true", help="run the experiments first")
    ap.add_argument("--budget", choices=("readme", "tiny"), default="readme",
                    help="with --run: the experiments' defaults (readme) or the tiny budgets")
    ap.add_argument("--reproduce", action="store_true",
                    help="re-run each committed result's own command and exit 1 where its "
                    "JSON differs (measured times and the provenance's date/cost aside)")
    ap.add_argument("--only", default=None, metavar="A,B",
                    help="with --run or --reproduce: these results only")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=ARGS",
                    help="with --run: the budget arguments of one result, e.g. "
                    "table7='--runs 200' (instead of --budget's)")
    args = ap.parse_args(argv)
    names = args.only.split(",") if args.only else list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        ap.error(f"--only: no result named {', '.join(unknown)} (have: "
                 f"{', '.join(EXPERIMENTS)})")
    if args.reproduce:
        found = reproduce(names)
        for name, diffs in found.items():
            print(f"{name}: " + ("reproduced" if not diffs else f"{len(diffs)} differences"))
            for d in diffs[:20]:
                print("  " + d)
        return 1 if any(found.values()) else 0
    if args.run:
        overrides = {}
        for item in args.set:
            name, _, text = item.partition("=")
            if name not in EXPERIMENTS:
                ap.error(f"--set: no result named {name!r}")
            overrides[name] = shlex.split(text)
        run(names, args.budget, overrides)
    old = README.read_text()
    new = render(old, load_results())
    if args.check:
        if new != old:
            sys.stdout.writelines(difflib.unified_diff(
                old.splitlines(True), new.splitlines(True), "README.md", "generated"))
            print("README.md's figures are stale: run `make figures`", file=sys.stderr)
            return 1
        return 0
    if new != old:
        README.write_text(new)
        print("README.md: figures rewritten from docs/results/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
