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
import os
import re
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_blocks import BLOCKS as _BLOCKS
from readme_blocks import is_nan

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


# ------------------------------------------------------------------------------ blocks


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
    **_BLOCKS, "runtimes": (tuple(EXPERIMENTS), block_runtimes)}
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
    if old == new or (is_nan(old) and is_nan(new)):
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
