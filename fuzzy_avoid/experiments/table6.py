"""`fuzzy-avoid experiment table6`: navigation under various obstacle courses (Table VI).

§VI-B: on each course ``course_k`` (k obstacles between the start ``start`` and the goal
``goal``) the robot navigates once, without sensor noise, with the navigator of
:mod:`fuzzy_avoid.core.navigator` and one obstacle-avoidance controller.  Measured against the
shortest path of the disc robot (:mod:`fuzzy_avoid.experiments.visibility`, obstacles grown
by R_v plus a 2 cm margin):

* p_a -- length of the path travelled (sum of the step lengths), p_e -- the shortest path
  to the goal region (the robot stops once within the goal tolerance, so the shortest path
  to the goal less the tolerance), E_r = (p_a - p_e) / p_e;
* d_ae -- distance of the robot's position at every time step from the shortest path:
  mean and max;
* time -- steps x dT until arrival (within the goal tolerance, 0.2 m);
* result -- arrived, collision (the robot disc touched an obstacle) or timeout.

Each controller runs inside the guard the avoidance node ships (the sonar filter and the
safety layer of :mod:`fuzzy_avoid.core.safety`); the same runs without them (raw readings, no
safety layer: the paper's method as published) are measured beside (``results_no_safety``
in the JSON).  ``--no-safety`` measures only the paper-faithful runs.

The paper's Table VI has nine rows with 9, 8, 7, 6, 5, 4, 3, 2 and 0 obstacles; we run
course_0 ... course_9 (course_1 has no paper row).  Every controller of
:mod:`fuzzy_avoid.experiments.baselines` is measured the same way.  Outputs: ``table6.md``
(the default rule base beside the paper, then every controller), ``table6.json``,
``table6_courses.png`` (all trajectories over the shortest paths) and one
``table6_course_K.png`` per course.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.navigator import GOAL_TOLERANCE, NavigatorParams
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.baselines import BASELINES
from fuzzy_avoid.experiments.common import guard_parameters, markdown_table
from fuzzy_avoid.experiments.evaluation import path_metrics, run_navigation
from fuzzy_avoid.experiments.visibility import (
    DEFAULT_MARGIN,
    Obstacles,
    ShortestPath,
    shortest_path,
)
from sim_node.world import load_world

#: Table VI as printed, by number of obstacles: p_a (cm), p_e (cm), E_r (%), ave d_ae (cm),
#: max d_ae (cm), time (s).
PAPER: dict[int, tuple[float, float, float, float, float, float]] = {
    9: (930.8, 878.1, 6.0, 15.2, 40.1, 55.5),
    8: (884.6, 838.5, 5.5, 14.0, 38.0, 54.8),
    7: (832.3, 793.4, 4.9, 12.4, 37.7, 53.7),
    6: (787.0, 754.6, 4.3, 10.7, 33.2, 53.0),
    5: (706.7, 680.8, 3.8, 8.6, 29.3, 49.9),
    4: (636.2, 616.5, 3.2, 7.3, 21.8, 47.3),
    3: (558.5, 545.9, 2.3, 5.4, 12.9, 43.9),
    2: (495.4, 487.1, 1.7, 3.9, 10.3, 41.5),
    0: (424.1, 422.9, 1.2, 3.1, 8.2, 38.1),
}
COURSES = tuple(f"course_{k}" for k in range(9, -1, -1))
DEFAULT_MAX_STEPS = 2000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "table6", run=_run,
        help="Table VI: path length vs the shortest path on the obstacle courses",
        description="Navigate course_9 ... course_0 once each (no noise) with every "
        "controller; p_a, p_e (visibility-graph shortest path of the disc robot), E_r, "
        "mean/max d_ae, time. Writes DIR/table6.md, DIR/table6.json and PNGs.",
    )
    sk.add_controllers(p)
    p.add_argument("--courses", default=",".join(COURSES), metavar="W,W,...",
                   help="worlds to run (default course_9 ... course_0)")
    p.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS,
                   help=f"time limit per run in steps of 0.3 s (default {DEFAULT_MAX_STEPS})")
    p.add_argument("--margin", type=float, default=None,
                   help="clearance margin beyond R_v for the shortest path (m, default 0.02)")
    sk.add_no_safety(p)
    sk.add_quiet(p)


def _cm(v: float) -> str:
    return f"{v:.3f}"


def measure(controllers: list[Any], courses: list[str], *, max_steps: int,
            margin: float, progress: Any = None, guard: Any = None,
            compare: Any = None) -> list[dict[str, Any]]:
    """Run every controller on every course; one JSON-able dict per course.

    ``guard`` (a :class:`fuzzy_avoid.core.safety.GuardConfig`, None = off) guards the runs in
    ``results``; with ``compare`` the same runs under that guard go to
    ``results_no_safety`` (without trajectories).
    """

    params = NavigatorParams()
    rows: list[dict[str, Any]] = []
    done = 0
    for name in courses:
        world = load_world(name)
        start = world.start("start")
        goal = world.goal("goal")
        sp = shortest_path(Obstacles.from_world(world), start[:2], goal, margin=margin)
        row: dict[str, Any] = {
            "course": world.name, "world": name, "obstacles": int(world.obstacle_count),
            "start": list(start), "goal": list(goal),
            "p_e_m": sp.length_to_region(params.goal_tolerance), "p_e_to_goal_m": sp.length,
            "shortest_path": sp.points.tolist(), "results": {},
        }
        if compare is not None:
            row["results_no_safety"] = {}
        for c in controllers:
            for key, cfg in (("results", guard), ("results_no_safety", compare)):
                if key not in row:
                    continue
                runs = run_navigation(world, c, runs=1, start="start", goal="goal",
                                      max_steps=max_steps, params=params, record=True,
                                      guard=cfg)
                m = path_metrics(runs, 0, sp)
                row[key][c.name] = {
                    **m.as_dict(),
                    "result": ("arrived" if m.arrived else "collision" if m.collided
                               else "timeout"),
                }
                if key == "results":
                    row[key][c.name]["trajectory"] = (
                        runs.trajectories[0][:, :2].round(4).tolist())
            done += 1
            if progress is not None:
                progress(done)
        rows.append(row)
    return rows


def _paper_cells(obstacles: int) -> list[str]:
    if obstacles not in PAPER:
        return ["—"] * 6
    pa, pe, er, ave, mx, t = PAPER[obstacles]
    return [_cm(pa / 100), _cm(pe / 100), f"{er:.1f} %", _cm(ave / 100), _cm(mx / 100),
            f"{t:.1f}"]


def _cells(r: dict[str, Any]) -> list[str]:
    ok = r["result"] == "arrived"
    return [
        _cm(r["p_a_m"]), f"{100 * r['E_r']:.1f} %" if ok else "—", _cm(r["mean_d_ae_m"]),
        _cm(r["max_d_ae_m"]), f"{r['time_s']:.1f}", r["result"],
    ]


def _summary_rows(rows: list[dict[str, Any]], names: list[str], key: str) -> list[list[Any]]:
    summary = []
    for name in names:
        res = [row[key][name] for row in rows]
        arrived = [r for r in res if r["result"] == "arrived"]
        hardest = max(rows, key=lambda row: row["obstacles"])
        h = hardest[key][name]
        summary.append([
            f"`{name}`", BASELINES.get(name, "rule-base file"),
            f"{len(arrived)}/{len(res)}", sum(r["result"] == "collision" for r in res),
            sum(r["result"] == "timeout" for r in res),
            f"{100 * sum(r['E_r'] for r in arrived) / len(arrived):.1f} %" if arrived else "—",
            (f"{100 * h['E_r']:.1f} %" if h["result"] == "arrived" else h["result"]),
            f"{sum(r['mean_d_ae_m'] for r in res) / len(res):.3f}",
            f"{sum(r['time_s'] for r in arrived) / len(arrived):.1f}" if arrived else "—",
        ])
    return summary


def markdown(rows: list[dict[str, Any]], names: list[str], missing: dict[str, str],
             margin: float, max_steps: int, guard: str = "off (raw readings, no safety "
             "layer)") -> str:
    out = ["# Table VI — navigation under various obstacle courses", ""]
    out.append(
        "One run per course and controller, no sensor noise, navigator of "
        "`fuzzy_avoid.core.navigator` (goal tolerance 0.2 m), time limit "
        f"{max_steps} steps of 0.3 s. p_e: shortest path of the robot's centre with "
        f"clearance R_v + {margin * 100:.0f} cm (tangent visibility graph) to the goal "
        "region (the robot stops within 0.2 m of the goal). Lengths in m, "
        "times in s; the paper's values converted from cm. E_r only for runs that arrived. "
        f"Guard: {guard}."
    )
    first = names[0] if names else None
    if first is not None:
        out += ["", f"## `{first}` beside the paper", ""]
        headers = ["course", "obstacles", "p_a", "p_e", "E_r", "ave d_ae", "max d_ae",
                   "time", "result", "paper p_a", "paper p_e", "paper E_r",
                   "paper ave d_ae", "paper max d_ae", "paper time"]
        body = []
        for row in rows:
            r = row["results"][first]
            c = _cells(r)
            body.append([row["course"], row["obstacles"], c[0], _cm(row["p_e_m"]), *c[1:],
                         *_paper_cells(row["obstacles"])])
        out.append(markdown_table(headers, body))
    out += ["", "## Every controller", ""]
    summary_headers = [
        "controller", "what", "arrived", "collisions", "timeouts", "mean E_r (arrived)",
        f"E_r on {max(r['obstacles'] for r in rows)} obstacles", "mean ave d_ae (m)",
        "mean time (s)"]
    out.append(markdown_table(summary_headers, _summary_rows(rows, names, "results")))
    if rows and "results_no_safety" in rows[0]:
        out += ["", "## Every controller without the guard (`--no-safety`: raw readings, "
                "no safety layer, the paper's method as published)", ""]
        out.append(markdown_table(summary_headers,
                                  _summary_rows(rows, names, "results_no_safety")))
    for name in names[1:]:
        out += ["", f"### `{name}`", ""]
        body = []
        for row in rows:
            c = _cells(row["results"][name])
            body.append([row["course"], row["obstacles"], c[0], _cm(row["p_e_m"]), *c[1:]])
        out.append(markdown_table(["course", "obstacles", "p_a", "p_e", "E_r", "ave d_ae",
                                   "max d_ae", "time", "result"], body))
    if first is not None:
        res = [row["results"][first] for row in rows]
        hardest = max(rows, key=lambda row: row["obstacles"])
        h = hardest["results"][first]
        collisions = sum(r["result"] == "collision" for r in res)
        er_ok = h["result"] == "arrived" and h["E_r"] <= 0.06
        out += ["", f"**Targets for `{first}`:** no collision on any course — "
                f"{'met' if collisions == 0 else f'missed ({collisions} collisions)'}; "
                f"E_r <= 6 % on the {hardest['obstacles']}-obstacle course — "
                + ("met" if er_ok else "missed")
                + (f" ({100 * h['E_r']:.1f} %)." if h["result"] == "arrived"
                   else f" ({h['result']}).")]
    if missing:
        out += ["", "Not measured (missing):", ""]
        out += [f"- `{k}`: {v}" for k, v in missing.items()]
    out += ["", "Pictures: `table6_courses.png` (all courses), `table6_course_K.png` "
            "(one per course): trajectories over the shortest path (black)."]
    return "\n".join(out) + "\n"


def plots(rows: list[dict[str, Any]], names: list[str], out: Path) -> list[Path]:
    """One picture per course and one of all: trajectories over the shortest path, whose
    label gives the row's p_e (to the goal region, as table6.md prints it)."""
    from fuzzy_avoid.plots import navigation as nvp

    plt = nvp.pyplot()
    paths = []
    n = len(rows)
    cols = min(5, n)
    grid_rows = (n + cols - 1) // cols
    big, axes = plt.subplots(grid_rows, cols, figsize=(4.2 * cols, 3.6 * grid_rows),
                             squeeze=False)
    for i, row in enumerate(rows):
        world = load_world(row["world"])
        # The path the table measured, with its own start and goal (without them the goal
        # defaults to the origin and the length to the goal region comes out wrong), and
        # labelled with the row's p_e so the picture prints the table's number.
        sp = ShortestPath(row["p_e_to_goal_m"], np.asarray(row["shortest_path"]), 0.0,
                          start=(float(row["start"][0]), float(row["start"][1])),
                          goal=(float(row["goal"][0]), float(row["goal"][1])))
        fig, ax = plt.subplots(figsize=(7, 5.5))
        for target in (ax, axes[i // cols][i % cols]):
            nvp.draw_world(target, world)
            nvp.draw_task(target, row["start"], row["goal"], sp, GOAL_TOLERANCE,
                          p_e=row["p_e_m"], decimals=3)
            for j, name in enumerate(names):
                r = row["results"][name]
                er = f", E_r {100 * r['E_r']:.1f} %" if r["result"] == "arrived" else ""
                nvp.draw_trajectory(target, np.asarray(r["trajectory"]),
                                    nvp.COLOURS[j % len(nvp.COLOURS)],
                                    f"{name} ({r['result']}{er})",
                                    r["result"] == "collision")
            target.set_title(f"{row['course']} ({row['obstacles']} obstacles)")
        ax.legend(fontsize=7, loc="best")
        paths.append(nvp.save(fig, out / f"table6_{row['course']}.png"))
    for k in range(n, grid_rows * cols):
        axes[k // cols][k % cols].axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    big.legend(handles, [lb.split(" (")[0] for lb in labels], loc="lower center",
               ncol=len(labels), fontsize=9)
    big.tight_layout(rect=(0, 0.04, 1, 1))
    paths.append(nvp.save(big, out / "table6_courses.png"))
    return paths


def _run(args: argparse.Namespace) -> int:
    if args.max_steps < 1:
        raise CliError("--max-steps must be >= 1", 2)
    margin = DEFAULT_MARGIN if args.margin is None else args.margin
    if margin < 0:
        raise CliError("--margin must be >= 0", 2)
    courses = [s.strip() for s in args.courses.split(",") if s.strip()]
    controllers, missing = sk.load_controllers(args.controllers, "table6")
    configs = list(sk.guards(args.no_safety).values())  # the guarded first, if any
    guard, compare = configs[0], (configs[1] if len(configs) > 1 else None)
    out = sk.output_dir(args)
    bar = sk.progress(len(courses) * len(controllers), "table6", args.quiet)
    rows = measure(controllers, courses, max_steps=args.max_steps, margin=margin,
                   progress=lambda d: bar.update(d), guard=guard, compare=compare)
    bar.close(len(courses) * len(controllers))
    cnames = [c.name for c in controllers]
    pics = plots(rows, cnames, out)
    params = {"controllers": cnames, "courses": courses, "max_steps": args.max_steps,
              "margin_m": margin, "noise": 0.0, "goal_tolerance_m": 0.2,
              "no_safety": bool(args.no_safety)}
    data = {"rows": rows, "missing": missing, "pictures": [p.name for p in pics],
            "guard": guard.describe(), "guard_parameters": guard_parameters(guard),
            "controller_provenance": sk.controller_provenance(controllers),
            "paper": {str(k): v for k, v in PAPER.items()}}
    sk.finish(out, "table6", data,
              markdown(rows, cnames, missing, margin, args.max_steps, guard.describe()), params)
    return 0
