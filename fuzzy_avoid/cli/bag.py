"""`fuzzy-avoid bag info|recover`: look into demonstration bags, repair unclosed ones.

* ``bag info DIR`` -- topics with types and message counts, time span, storage details,
  whether the bag was closed cleanly, and how many training pairs
  :func:`fuzzy_avoid.bag.pairs.read_pairs` extracts (with the skipped commands by reason);
  ``--json`` prints the same as one JSON object.
* ``bag recover DIR`` -- rebuilds what a clean close would have written (MCAP summary and
  indexes, the ``rosbag2`` metadata record, ``metadata.yaml``) for a bag whose recorder was
  killed; the original file is kept as ``*.mcap.unrecovered`` unless ``--no-backup``.

``bag recover`` takes the bag directory only (it rewrites the directory's metadata.yaml too),
so when ``bag info`` is given a ``.mcap`` file that needs recovering, the command it
advises names the file's bag directory.  When a bag is not closed, ``bag info`` says why:
what is wrong with its ``metadata.yaml`` (unreadable, incomplete, listing missing files),
and the warnings of reading its training pairs.  A bag with damaged chunks is DAMAGED,
closed or not, with every damaged chunk and the messages it held; a bag that ``bag recover``
rebuilt without some of its data says what was dropped rather than "closed cleanly".
Every string that comes from the bag (topic names, types, metadata) is printed escaped.
"""

from __future__ import annotations

import argparse
import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fuzzy_avoid.bag.inspect import BagScan, bag_files, scan_bag
from fuzzy_avoid.bag.pairs import read_pairs
from fuzzy_avoid.bag.recovery import recover_bag
from fuzzy_avoid.bag.text import shell_quote, shown_text
from fuzzy_avoid.core.constants import TIME_STEP
from fuzzy_avoid.errors import BagError, CliError


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "bag",
        help="inspect or recover rosbag2 MCAP demonstration bags",
        description="Inspect demonstration bags (topics, counts, duration, training pairs) "
        "or rebuild the index and metadata of a bag whose recorder was killed.",
    )
    bag_sub = p.add_subparsers(dest="bag_command", metavar="ACTION")
    info = bag_sub.add_parser(
        "info", help="topics, types, counts, duration and training pairs of a bag",
        description="Print what a bag holds and how many (d, y2d) training pairs "
        "fuzzy_avoid.bag.pairs.read_pairs extracts from it.")
    info.add_argument("bag", type=Path, help="rosbag2 directory (or a .mcap file)")
    info.add_argument("--time-step", type=float, default=None,
                      help="decision period for the pairs, s (default 0.3)")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=_info)
    rec = bag_sub.add_parser(
        "recover", help="rebuild summary, index and metadata.yaml of an unclosed bag",
        description="Rebuild what a clean close would have written (MCAP summary and "
        "indexes, metadata.yaml) from a bag whose recorder was killed, or rewrite a bag "
        "with damaged chunks without them. Every good chunk is kept; an incomplete last "
        "record and damaged chunks are dropped, and the command says what they held.")
    rec.add_argument("bag", type=Path, help="rosbag2 directory")
    rec.add_argument("--no-backup", action="store_true",
                     help="do not keep the original file as *.mcap.unrecovered")
    rec.set_defaults(func=_recover)
    p.set_defaults(func=lambda _args: _usage(p))


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _pairs(path: Path, time_step: float | None) -> dict[str, Any]:
    """Training pairs the bag gives (or why it gives none)."""

    step = TIME_STEP if time_step is None else time_step
    try:
        pairs = read_pairs([path], time_step=step)
    except BagError as exc:
        return {"pairs": 0, "time_step": step, "reason": " ".join(str(exc).split())}
    return {
        "pairs": len(pairs),
        "time_step": step,
        "skipped": {k: v for k, v in pairs.skipped.items() if v},
        "clipped": pairs.clipped,
        "summary": pairs.summary(),
        "warnings": list(pairs.warnings),
    }


#: Damaged parts listed one by one by ``bag info`` (the rest are counted).
_LOSS_LINES = 20


def _not_closed_because(scan: BagScan) -> str:
    """Why a bag is not closed cleanly, in a few words."""
    if not all(f.closed for f in scan.files):
        return "recorder killed?"
    if scan.metadata_problem is not None:
        return "its metadata.yaml is unreadable or incomplete"
    if scan.missing_files:
        return "its metadata.yaml lists files that are not there"
    return "no metadata.yaml: recorder killed?"


def _recover_advice(scan: BagScan) -> str:
    """A ``bag recover`` command that accepts this bag: the bag directory, also when ``bag
    info`` was given one of its ``.mcap`` files (recover refuses a file)."""
    if not scan.single_file:
        return f"run `fuzzy-avoid bag recover {shell_quote(scan.path)}`"
    parent = scan.path.parent
    try:
        in_bag = any(f.name == scan.path.name for f in bag_files(parent).files)
    except BagError:
        in_bag = False
    if in_bag:
        return (f"run `fuzzy-avoid bag recover {shell_quote(parent)}` (the bag "
                f"directory of {scan.path.name})")
    return (f"{scan.path.name} is not one of the files of the bag in {parent}: move it into "
            "a directory of its own and run `fuzzy-avoid bag recover` on that directory")


def _metadata_lines(scan: BagScan) -> list[str]:
    """What is wrong with a bag directory's metadata.yaml (nothing for a single file)."""
    if scan.single_file:
        return []
    lines = []
    if scan.metadata_problem is not None:
        lines.append(f"metadata:   {scan.metadata_problem}")
    if scan.missing_files:
        lines.append(f"metadata:   {scan.path / 'metadata.yaml'} lists "
                     f"{', '.join(scan.missing_files)}, not in the bag directory")
    return lines


def _lost_text(scan: BagScan) -> str:
    lost = [f.lost for f in scan.files if f.losses]
    if any(n is None for n in lost):
        return "an unknown number of messages"
    total = sum(n or 0 for n in lost)
    return f"{total} message{'s' if total != 1 else ''}"


def _state(scan: BagScan) -> str:
    """The bag's state in a few words, with the command that repairs it."""
    dropped = [f for f in scan.files if f.dropped_by_recovery]
    if scan.damaged:
        parts = sum(len(f.losses) for f in scan.files)
        closed = "closed" if scan.closed else f"NOT CLOSED ({_not_closed_because(scan)})"
        return (f"DAMAGED: {_lost_text(scan)} lost in {parts} damaged part(s) (listed below), "
                f"{closed}: showing what is readable; {_recover_advice(scan)} to rewrite it "
                "without them")
    if not scan.closed:
        return (f"NOT CLOSED ({_not_closed_because(scan)}): showing what is readable; "
                + _recover_advice(scan))
    if dropped:
        return ("closed, rebuilt by `fuzzy-avoid bag recover`, which dropped data (listed "
                "below)")
    return "closed cleanly"


def _loss_lines(scan: BagScan) -> list[str]:
    losses = [line for f in scan.files for line in f.losses]
    lines = [f"damaged:    {line}" for line in losses[:_LOSS_LINES]]
    if len(losses) > _LOSS_LINES:
        lines.append(f"damaged:    ... and {len(losses) - _LOSS_LINES} more")
    lines += [f"recovered:  `bag recover` dropped: {f.dropped_by_recovery}"
              for f in scan.files if f.dropped_by_recovery]
    return lines


def _info(args: argparse.Namespace) -> int:

    if args.time_step is not None and not args.time_step > 0:
        raise CliError(f"--time-step must be > 0, got {args.time_step}", code=2)
    scan = scan_bag(args.bag)
    pairs = _pairs(args.bag, args.time_step)
    start = scan.start_ns
    report: dict[str, Any] = {
        "bag": str(scan.path),
        "closed": scan.closed,
        "damaged": scan.damaged,
        "storage": "mcap",
        "metadata_yaml": scan.metadata_yaml is not None,
        "metadata_problem": scan.metadata_problem,
        "missing_files": scan.missing_files,
        "files": [
            {"path": f.path.name, "bytes": f.size, "closed": f.closed,
             "compression": f.compression, "messages": f.message_count,
             "profile": f.profile, "library": f.library,
             **({"problem": f.problem} if f.problem else {}),
             **({"damaged": f.losses, "lost_messages": f.lost} if f.losses else {}),
             **({"summary_problem": f.summary_problem} if f.summary_problem else {}),
             **({"dropped_by_recovery": f.dropped_by_recovery}
                if f.dropped_by_recovery else {})}
            for f in scan.files
        ],
        "start_ns": start,
        "start": None if start is None else
        datetime.fromtimestamp(start / 1e9, UTC).isoformat(timespec="milliseconds"),
        "duration_s": round(scan.duration_s, 3),
        "messages": scan.message_count,
        "topics": [
            {"name": t.name, "type": t.msgtype, "count": t.count,
             "offered_qos": len(t.offered_qos)}
            for t in sorted(scan.topics.values(), key=lambda t: t.name)
        ],
        "custom_data": scan.custom_data,
        "training_pairs": pairs,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    size = sum(f.size for f in scan.files)
    state = _state(scan)
    no_metadata = (not scan.single_file and scan.metadata_yaml is None
                   and scan.metadata_problem is None)
    lines = [
        f"bag:        {scan.path}",
        f"state:      {state}",
        f"storage:    mcap, {len(scan.files)} file(s), {size / 1e6:.2f} MB, chunks "
        f"{','.join(sorted({f.compression for f in scan.files}))}"
        + ("; no metadata.yaml" if no_metadata else ""),
    ]
    lines += _metadata_lines(scan)
    lines += [f"problem:    {f.path.name}: {f.problem}" for f in scan.files if f.problem]
    lines += [f"summary:    {f.path.name}: {f.summary_problem}" for f in scan.files
              if f.summary_problem and not f.closed]
    lines += _loss_lines(scan)
    lines += [
        f"start:      {report['start'] or '-'}",
        f"duration:   {scan.duration_s:.3f} s",
        f"messages:   {scan.message_count}",
        "topics:",
    ]
    width = max((len(t["name"]) for t in report["topics"]), default=5)
    twidth = max((len(t["type"]) for t in report["topics"]), default=4)
    for t in report["topics"]:
        lines.append(f"  {t['name']:<{width}}  {t['type']:<{twidth}}  {t['count']:>8}")
    for key, value in scan.custom_data.items():
        lines.append(f"custom:     {key}: {value}")
    if "reason" in pairs:
        lines.append(f"training pairs: 0 ({pairs['reason']})")
    else:
        lines.append(f"training pairs: {pairs['pairs']} (read_pairs, time step "
                     f"{pairs['time_step']:g} s): {pairs['summary']}")
        lines += [f"  warning: {w}" for w in pairs["warnings"]]
    print("\n".join(shown_text(line) for line in lines))  # every line may hold bag strings
    return 0


def _recover(args: argparse.Namespace) -> int:
    report = recover_bag(args.bag, keep_original=not args.no_backup)
    lines: list[str] = []
    if not report.recovered:
        lines.append(f"{report.bag}: nothing to do, {report.note} ({report.message_count} "
                     "messages)")
    elif report.dropped:
        lost = ("an unknown number of" if report.lost is None else str(report.lost))
        lines.append(f"{report.bag}: {report.note}; {report.message_count} messages indexed; "
                     f"NOT everything was kept: {lost} messages lost")
    else:
        lines.append(f"{report.bag}: {report.note}; {report.message_count} messages indexed")
    lines += [f"  dropped: {dropped}" for dropped in report.dropped]
    if report.backups:
        lines.append("  original kept as " + ", ".join(b.name for b in report.backups))
    print("\n".join(shown_text(line) for line in lines))
    return 0
