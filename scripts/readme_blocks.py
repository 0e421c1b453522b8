"""The README's generated result blocks, one function per block (scripts/readme_figures.py
rewrites the README with them).

Each function takes the results it reads (name -> the experiment's JSON as committed under
``docs/results/``) and returns the block's Markdown, ending with the command, commit and
date behind its numbers.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from typing import Any

# ------------------------------------------------------------------------------ helpers


def pct(x: float | None, digits: int = 1) -> str:
    return "n/a" if x is None or is_nan(x) else f"{100 * x:.{digits}f} %"


def num(x: float | None, digits: int = 3) -> str:
    return "n/a" if x is None or is_nan(x) else f"{x:.{digits}f}"


def is_nan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


def signed(x: float | None, digits: int = 2) -> str:
    return "n/a" if x is None or is_nan(x) else f"{x:+.{digits}f}"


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


#: Block name -> (the result files it reads, the function that writes it); the run-time
#: block is readme_figures.py's (it knows the experiments' order).
BLOCKS: dict[str, tuple[tuple[str, ...], Callable[[Mapping[str, Mapping[str, Any]]], str]]] = {
    "generalize": (("generalize",), block_generalize),
    "table6": (("table6",), block_table6),
    "table7": (("table7", "table7_inputs"), block_table7),
    "learning": (("fig8", "table3", "table5", "compare"), block_learning),
    "learning_curve": (("learning_curve",), block_learning_curve),
}
