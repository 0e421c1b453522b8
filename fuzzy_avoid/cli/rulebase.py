"""`fuzzy-avoid rulebase show|eval|diff|export|plot`: look at, compare, evaluate, convert.

FILE is a rule-base JSON file, a fuzzylite ``.fll`` file written by ``export``, or a
built-in name (``paper-initial``, ``default``).  matplotlib is imported by the ``plot``
command only, so that ``fuzzy-avoid --help`` stays fast.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.core.constants import D_MAX
from fuzzy_avoid.core.coverage import rule_coverage
from fuzzy_avoid.core.rule_diff import SPEED_TOL, STEER_TOL, rule_diff
from fuzzy_avoid.core.rulebase import coverage_gaps, rule_label_text
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.files import fll
from fuzzy_avoid.files import rulebase_json as rulebase_io
from fuzzy_avoid.files.fll import export_fll
from fuzzy_avoid.files.rulebase_json import save_rulebase

if TYPE_CHECKING:
    import numpy as np

    from fuzzy_avoid.core.rulebase import RuleBase

_FILE_HELP = "rule-base file (.json, or .fll from export) or built-in name: paper-initial, default"


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "rulebase",
        help="show, evaluate, export or plot a fuzzy rule base",
        description="Inspect a fuzzy rule base (243 rules over 5 group distances): print it, "
        "evaluate it on distances, convert it to JSON or fuzzylite FLL, or draw it.",
    )
    actions = p.add_subparsers(dest="rulebase_action", metavar="ACTION", parser_class=type(p))

    show = actions.add_parser(
        "show", help="summary and the table of the 243 rules",
        description="Print where the rule base came from, its breakpoints, coverage, and "
        "the 243 rules (labels -> speed m/s, steer in degrees per step).  Rule coverage "
        "(which rules training data fires: the rest keep their initial steering) is in the "
        "provenance of a train-sl rule base; --bags measures it on any bags.",
    )
    show.add_argument("file", metavar="FILE", help=_FILE_HELP)
    show.add_argument("--bags", metavar="BAG", nargs="+", type=Path,
                      help="also print the rule coverage of these bags' training pairs")
    show.set_defaults(func=_show)

    ev = actions.add_parser(
        "eval", help="outputs for five distances, or for each row of a CSV file",
        description="Print the speed (m/s) and the steering (rad per step, and degrees) the "
        "rule base gives for the five group distances D1..D5 in metres, at full precision; "
        "or with --csv read rows of five distances and write 'speed,steer' rows (m/s, rad "
        "per step) to stdout (a header line in gives a header line out).  Each distance is "
        "R_v plus the nearest reading of three sonars, looking (base_link, counter-clockwise, "
        "0 = ahead): d1 left s01-s03 (+105..+75 deg), d2 front-left s04-s06 (+60..+30), d3 "
        "ahead s07-s09 (+15..-15), d4 front-right s10-s12 (-30..-60), d5 right s13-s15 "
        "(-75..-105); each sonar's cone is 15 deg wide.  A positive steer turns left.",
    )
    ev.add_argument("file", metavar="FILE", help=_FILE_HELP)
    ev.add_argument("distances", metavar="D", nargs="*", type=_distance,
                    help="five group distances d1..d5 in metres (left to right)")
    ev.add_argument("--csv", metavar="IN.csv", type=Path,
                    help="CSV file of five distances per row ('-' = stdin)")
    ev.set_defaults(func=_eval)

    diff = actions.add_parser(
        "diff", help="which rules changed from A to B, how far, and how often they fire",
        description="Compare two rule bases rule by rule: how many speed and steering "
        "centres moved from A to B, in which direction (slower where the front is near? "
        "turning further away from the nearer side?), and -- unless --no-usage -- how often "
        "each rule fires when B drives alone (unguarded, no goal) in held-out generated "
        "worlds of the tune split, so the changes that matter come first.",
    )
    diff.add_argument("a", metavar="A", help=_FILE_HELP)
    diff.add_argument("b", metavar="B", help=_FILE_HELP)
    diff.add_argument("--top", type=int, default=20, help="moved rules listed (default 20)")
    diff.add_argument("--worlds", type=int, default=10,
                      help="tune-split worlds B drives in to measure usage (default 10)")
    diff.add_argument("--starts", type=int, default=5, help="starts per world (default 5)")
    diff.add_argument("--no-usage", action="store_true", help="do not drive B (faster)")
    diff.add_argument("--json", action="store_true", help="print the summary as JSON")
    diff.set_defaults(func=_diff)

    ex = actions.add_parser(
        "export", help="write the rule base as JSON (.json) or fuzzylite FLL (.fll)",
        description="Write FILE as a rule-base JSON file or as fuzzylite FLL that "
        "reproduces its outputs; the type follows the suffix of OUT.",
    )
    ex.add_argument("file", metavar="FILE", help=_FILE_HELP)
    ex.add_argument("-o", "--output", metavar="OUT", type=Path, required=True,
                    help="output file: .json or .fll")
    ex.set_defaults(func=_export)

    pl = actions.add_parser(
        "plot", help="draw membership functions and a steering surface",
        description="Draw the membership functions of the five inputs (like the paper's "
        "Fig. 4), the steering output as a surface over two inputs, and the output centres.",
    )
    pl.add_argument("file", metavar="FILE", help=_FILE_HELP)
    pl.add_argument("-o", "--output", metavar="OUT.png", type=Path, required=True,
                    help="image file (.png, .pdf or .svg)")
    pl.add_argument("--surface", metavar=("I", "J"), nargs=2, type=int, default=[2, 4],
                    help="the two inputs (1..5) spanning the steering surface (default: 2 4)")
    pl.add_argument("--others", metavar="M", type=_distance, default=None,
                    help="distance (m) of the other inputs on the surface (default: d_max "
                    "= 2.3)")
    pl.set_defaults(func=_plot)

    def _no_action(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(func=_no_action)


def _distance(text: str) -> float:
    """argparse type: a finite number of metres."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a distance in metres: {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"distances must be finite, got {text!r}")
    return value


def load_any(source: str) -> tuple[RuleBase, str]:
    """A rule base from a JSON file, an FLL file or a built-in name, and a label for it."""

    if source in rulebase_io.BUILTIN_NAMES:
        rb = rulebase_io.load_rulebase(source)
        where = (str(rulebase_io.default_rulebase_resource()) if source == "default"
                 else "built in: fuzzy_avoid.core.rulebase.paper_initial")
        return rb, f"{source} ({where})"
    if Path(source).suffix.lower() == ".fll":
        return fll.read_fll(source), source
    return rulebase_io.load_rulebase(source), source


# ----------------------------------------------------------------------------- show


def _show(args: argparse.Namespace) -> int:

    rb, label = load_any(args.file)
    pairs = read_pairs(args.bags) if args.bags else None  # errors before any output
    out = sys.stdout
    print(f"rule base: {label}", file=out)
    print("provenance:", file=out)
    _print_mapping(rb.provenance, out, indent="  ")
    print("breakpoints x1..x7 (m):", file=out)
    print("        " + "".join(f"{f'x{r + 1}':>9}" for r in range(7)), file=out)
    for i in range(rb.breakpoints.shape[1]):
        row = "".join(f"{v:9.4f}" for v in rb.breakpoints[:, i])
        print(f"  d{i + 1}    {row}", file=out)
    print(f"speed centres b_1j: {rb.speed.min():.4f} .. {rb.speed.max():.4f} m/s", file=out)
    steer_deg = np.degrees(rb.steer)
    print(f"steer centres b_2j: {steer_deg.min():.3f} .. {steer_deg.max():.3f} deg per step",
          file=out)
    gaps = coverage_gaps(rb.breakpoints)
    if gaps:
        print(f"coverage: {len(gaps)} GAP(S) -- no rule fires there and the output is (0, 0):",
              file=out)
        for gap in gaps:
            print(f"  {gap}", file=out)
            print(f"fuzzy-avoid: warning: {args.file}: {gap}", file=sys.stderr)
    else:
        print("coverage: complete (at every distance some set of every input fires)", file=out)
    if pairs is not None:
        print(f"pairs: {pairs.summary()}", file=out)
        print(rule_coverage(rb, pairs.d).text(), file=out)
    print(f"rules ({len(rb.speed)}): j  d1 d2 d3 d4 d5 -> speed (m/s)  steer (deg)", file=out)
    for j in range(len(rb.speed)):
        print(f"  {j:3d}  {rule_label_text(j)}  ->  {rb.speed[j]:7.4f}  {steer_deg[j]:9.3f}",
              file=out)
    return 0


def _print_mapping(value: object, out: TextIO, indent: str) -> None:
    if isinstance(value, dict):
        if not value:
            print(f"{indent}(none)", file=out)
        for key, item in value.items():
            if isinstance(item, dict) and item:
                print(f"{indent}{key}:", file=out)
                _print_mapping(item, out, indent + "  ")
            else:
                print(f"{indent}{key}: {item}", file=out)
    else:
        print(f"{indent}{value}", file=out)


# ----------------------------------------------------------------------------- eval


def _diff(args: argparse.Namespace) -> int:

    from fuzzy_avoid.experiments.validation import inputs_alone
    from sim_node.worldgen import split_seeds

    a, label_a = load_any(args.a)
    b, label_b = load_any(args.b)
    if args.top < 0 or args.worlds < 1 or args.starts < 1:
        raise CliError("--top must be >= 0, --worlds and --starts >= 1", 2)
    usage = None
    if not args.no_usage:
        seen = inputs_alone(b, split_seeds("tune", args.worlds), starts=args.starts,
                            steps=300)
        cov = rule_coverage(b, seen)
        usage = cov.total_strength / max(cov.inputs, 1)
    d = rule_diff(a, b, usage)
    summary = d.summary()
    if args.json:
        print(json.dumps({"a": label_a, "b": label_b, **summary, "rules": d.ranked(args.top)}))
        return 0
    out = sys.stdout
    print(f"A: {label_a}\nB: {label_b}", file=out)
    print(f"rules moved (speed > {SPEED_TOL} m/s or steer > {math.degrees(STEER_TOL):.1f} deg): "
          f"{summary['rules_moved']} of 243 (speed {summary['speed_moved']}, steer "
          f"{summary['steer_moved']}); breakpoints moved by up to "
          f"{summary['breakpoint_shift_m']:.4f} m", file=out)
    print(f"mean change: speed {summary['mean_d_speed']:+.4f} m/s, |steer| "
          f"{summary['mean_abs_d_steer_deg']:.2f} deg, away from the nearer side "
          f"{summary['mean_away_deg']:+.2f} deg", file=out)
    for label, row in summary["by_front"].items():
        print(f"  front d3 {label}: {row['rules']} rules, speed {row['mean_d_speed']:+.4f} m/s, "
              f"away {row['mean_away_deg']:+.2f} deg", file=out)
    if "usage_weighted" in summary:
        u = summary["usage_weighted"]
        print(f"weighted by how often B's rules fire in {args.worlds} x {args.starts} held-out "
              f"runs: speed {u['mean_d_speed']:+.4f} m/s, |steer| "
              f"{u['mean_abs_d_steer_deg']:.2f} deg, away {u['mean_away_deg']:+.2f} deg; the "
              f"moved rules carry {100 * u['share_of_use_in_moved_rules']:.1f} % of the use",
              file=out)
    rows = d.ranked(args.top)
    if rows:
        print("  rule  d1 d2 d3 d4 d5   speed (m/s)   steer (deg)   away (deg)   usage",
              file=out)
    for r in rows:
        use = "" if r["usage"] is None else f"{100 * r['usage']:6.2f} %"
        print(f"  {r['rule']:4d}  {r['labels']}  {r['d_speed']:+11.4f}  {r['d_steer_deg']:+11.2f}"
              f"  {r['away_deg']:+10.2f}   {use}", file=out)
    return 0


def _eval(args: argparse.Namespace) -> int:
    if args.csv is not None and args.distances:
        raise CliError("give either five distances or --csv, not both", code=2)
    if args.csv is None and len(args.distances) != 5:
        raise CliError(f"eval needs five distances D1..D5 in metres (got "
                       f"{len(args.distances)}) or --csv IN.csv", code=2)
    rb, _ = load_any(args.file)
    if args.csv is None:
        speed, steer = rb.infer(args.distances).tolist()
        side = "left" if steer > 0 else "right" if steer < 0 else "straight"
        print(f"speed {speed!r} m/s\n"
              f"steer {steer!r} rad per step ({math.degrees(steer):+.3f} deg, {side})")
        return 0
    d, header = _read_csv(args.csv)
    y = rb.infer(d).tolist() if len(d) else []
    lines = ["speed,steer"] if header else []
    lines += [f"{speed!r},{steer!r}" for speed, steer in y]
    if lines:
        sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _read_csv(path: Path) -> tuple[np.ndarray, bool]:
    """Rows of five finite distances; an optional non-numeric header line; blank lines and
    '#' comments skipped.  Every problem names the file and line: nothing is written
    before all rows are read."""

    name = "<stdin>" if str(path) == "-" else str(path)
    try:
        text = sys.stdin.read() if str(path) == "-" else path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise CliError(f"{name}: cannot read: {detail}") from None
    rows: list[list[float]] = []
    header = False
    for lineno, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        cells = [f.strip() for f in fields]
        if len(cells) != 5:
            raise CliError(f"{name}: line {lineno}: expected 5 distances, got {len(cells)}")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows and not header and all(not _is_number(c) for c in cells):
                header = True  # e.g. d1,d2,d3,d4,d5
                continue
            bad = next(c for c in cells if not _is_number(c))
            raise CliError(f"{name}: line {lineno}: not a distance: {bad!r}") from None
        for col, v in enumerate(values):
            if not math.isfinite(v):
                raise CliError(f"{name}: line {lineno}: d{col + 1} is {v}: distances must be "
                               f"finite (metres)")
        rows.append(values)
    return np.array(rows, dtype=float).reshape(-1, 5), header


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------------- export / plot


def _export(args: argparse.Namespace) -> int:
    out: Path = args.output
    suffix = out.suffix.lower()
    if suffix not in (".json", ".fll"):
        raise CliError(f"{out}: unknown output type {suffix or '(no suffix)'!r}: use .json "
                       f"(rule-base file) or .fll (fuzzylite)", code=2)
    rb, _ = load_any(args.file)
    if suffix == ".json":
        save_rulebase(rb, out)
    else:
        export_fll(rb, out)
    print(f"wrote {out}", file=sys.stderr)
    return 0


def _plot(args: argparse.Namespace) -> int:
    out: Path = args.output
    from fuzzy_avoid.plots.rulebase import PLOT_SUFFIXES, plot_rulebase

    if out.suffix.lower() not in PLOT_SUFFIXES:
        raise CliError(f"{out}: unknown image type {out.suffix or '(no suffix)'!r}: use "
                       f"{', '.join(PLOT_SUFFIXES)}", code=2)
    i, j = args.surface
    if not (1 <= i <= 5 and 1 <= j <= 5) or i == j:
        raise CliError(f"--surface needs two different inputs among 1..5, got {i} {j}", code=2)
    rb, label = load_any(args.file)
    plot_rulebase(rb, out, title=f"rule base: {label}", surface_inputs=(i - 1, j - 1),
                  others=D_MAX if args.others is None else args.others)
    print(f"wrote {out}", file=sys.stderr)
    return 0
