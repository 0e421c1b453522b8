"""Fuzzing the bag readers: damaged copies of the shipped bags, zero tracebacks, zero hangs.

Each case copies a bag (by default one of ``bags/``) and damages its MCAP file in one of
the ways real files get damaged or an attacker would choose:

* ``bitflip`` -- one to eight bits flipped anywhere in the file;
* ``truncate`` -- the file cut at a random byte;
* ``chunk_length`` -- one length or size field of a chunk record (its record length, its
  records' length, its declared uncompressed size, its compression name's length) or of a
  message index set to a neighbouring, zero, huge or random value;
* ``summary`` -- bits flipped in the summary or footer only;
* ``zeros`` -- up to 4 KiB zeroed at a random place.

Then, in a forked child (so a hang can be killed and its peak memory read), it runs what a
user would: ``scan_bag`` (``bag info``), ``iter_bag_messages`` read to the end (the reader
of ``train-sl``), every tenth case ``read_pairs``, every third ``recover_bag`` followed by
a scan of the result.  A case fails on an exception that is not the package's own one-line
error (a traceback for the user), an error message of more than one line, a recovered bag
that is not whole or does not hold exactly the messages the damaged one had readable, or
no answer within ``--timeout`` seconds (a hang).  It prints the counts, the time and peak
resident memory per case, and, as the baseline measured in the same run, the same
operations on the undamaged bag (``recover_bag`` on it cut after its data section, as a
killed recorder leaves it).  A miss is an operation slower than 5 s and than 3 times its
baseline (on a loaded machine the undamaged bag itself may take longer than 5 s), or a
case over 300 MB.

    .venv/bin/python bench/bench_fuzz.py                 # 1000 cases on the shipped bags
    .venv/bin/python bench/bench_fuzz.py --cases 50 --bag some_bag_dir --seed 3

Exit status 1 if any case failed, hung or missed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import struct
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parent.parent
MUTATIONS = ("bitflip", "truncate", "chunk_length", "summary", "zeros")
TARGET_S = 5.0
TARGET_MB = 300.0
#: An operation on a damaged copy slower than this many times the same operation on the
#: undamaged bag (and than TARGET_S) counts as a miss: damage must not cost more work.
SLOW_RATIO = 3.0


def chunk_fields(mcap: bytes) -> list[tuple[int, int]]:
    """(offset, width) of the length and size fields of every chunk and message index,
    found by walking the intact file's records (opcode, u64 length)."""
    fields: list[tuple[int, int]] = []
    pos = 8
    while pos + 9 <= len(mcap):
        opcode, length = struct.unpack_from("<BQ", mcap, pos)
        if opcode == 0x06:  # Chunk: length; uncompressed size; compression length; records
            (clen,) = struct.unpack_from("<I", mcap, pos + 9 + 28)
            fields += [(pos + 1, 8), (pos + 9 + 16, 8), (pos + 9 + 28, 4),
                       (pos + 9 + 32 + clen, 8)]
        elif opcode == 0x07:  # MessageIndex: length; records length
            fields += [(pos + 1, 8), (pos + 9 + 2, 4)]
        elif opcode == 0x0F:  # DataEnd: the summary follows
            break
        pos += 9 + length
    return fields


def mutate(data: bytes, fields: list[tuple[int, int]], summary_start: int,
           rng: np.random.Generator) -> tuple[str, bytes]:
    kind = MUTATIONS[int(rng.integers(len(MUTATIONS)))]
    out = bytearray(data)
    size = len(out)
    if kind == "bitflip":
        for _ in range(int(rng.integers(1, 9))):
            out[int(rng.integers(size))] ^= 1 << int(rng.integers(8))
    elif kind == "truncate":
        out = out[: int(rng.integers(size))]
    elif kind == "chunk_length":
        offset, width = fields[int(rng.integers(len(fields)))]
        old = int.from_bytes(out[offset:offset + width], "little")
        top = (1 << (8 * width)) - 1
        choices = [0, 1, old + 1, max(0, old - 1), old + int(rng.integers(1, 4096)),
                   max(0, old - int(rng.integers(1, 4096))), 2 * old, top, top >> 1,
                   int(rng.integers(0, 2**62))]
        new = min(top, choices[int(rng.integers(len(choices)))])
        out[offset:offset + width] = new.to_bytes(width, "little")
    elif kind == "summary":
        for _ in range(int(rng.integers(1, 5))):
            out[int(rng.integers(summary_start, size))] ^= 1 << int(rng.integers(8))
    else:
        start = int(rng.integers(size))
        end = min(size, start + int(rng.integers(1, 4097)))
        out[start:end] = bytes(end - start)
    return kind, bytes(out)


def run_case(bag: Path, pairs: bool, recover: bool) -> dict[str, Any]:
    """What a user's commands do with ``bag``; raises on anything but a one-line error."""
    from fuzzy_avoid.bag.inspect import scan_bag
    from fuzzy_avoid.bag.pairs import read_pairs
    from fuzzy_avoid.bag.reader import iter_bag_messages
    from fuzzy_avoid.bag.recovery import recover_bag
    from fuzzy_avoid.errors import FuzzyAvoidError

    result: dict[str, Any] = {"errors": [], "op_s": {}}

    def attempt(what: str, action: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return action()
        except FuzzyAvoidError as exc:  # the package's own error: must be one line
            text = str(exc)
            if "\n" in text:
                raise AssertionError(f"{what}: a multi-line error: {text!r}") from None
            result["errors"].append(f"{what}: {text[:160]}")
            return None
        finally:
            result["op_s"][what] = result["op_s"].get(what, 0.0) + time.perf_counter() - t0

    scan = attempt("scan_bag", lambda: scan_bag(bag))
    opened = attempt("read", lambda: iter_bag_messages(bag))
    if opened is not None:
        info, messages = opened
        count = attempt("read", lambda: sum(1 for _ in messages))
        if count is not None and count != info.message_count:
            raise AssertionError(f"read {count} messages, the info counts {info.message_count}")
        result["readable"] = count
    if pairs:
        got = attempt("read_pairs", lambda: read_pairs(bag))
        result["pairs"] = None if got is None else len(got)
    if recover and scan is not None:
        report = attempt("recover_bag", lambda: recover_bag(bag))
        if report is not None:
            after = attempt("scan_bag", lambda: scan_bag(bag))
            if after is None:
                raise AssertionError("the recovered bag does not open")
            if not after.closed or after.damaged:
                raise AssertionError("the recovered bag is not whole")
            if "readable" in result and after.message_count != result["readable"]:
                raise AssertionError(f"recovered {after.message_count} messages of "
                                     f"{result['readable']} readable")
            result["recovered"] = after.message_count
    return result


class Children:
    """Cases run in forked children, ``jobs`` at a time; each one's outcome, wall time and
    peak RSS (MB; the child's high-water mark, which includes the pages it shares with
    this process)."""

    def __init__(self, jobs: int, timeout: float) -> None:
        self.jobs, self.timeout = jobs, timeout
        self.running: dict[int, tuple[int, float, Any]] = {}  # pid -> (fd, start, tag)

    def start(self, tag: Any, bag: Path, pairs: bool, recover: bool) -> None:
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child
            os.close(read_fd)
            try:
                outcome = {"status": "ok", **run_case(bag, pairs, recover)}
            except BaseException:  # noqa: BLE001 - everything else is what a user would see
                outcome = {"status": "traceback", "detail": traceback.format_exc()[-2000:]}
            with os.fdopen(write_fd, "w") as fh:
                json.dump(outcome, fh)
            os._exit(0)
        os.close(write_fd)
        self.running[pid] = (read_fd, time.perf_counter(), tag)

    def finished(self) -> list[tuple[Any, dict[str, Any]]]:
        """Wait until at least one child is done (or hung); their (tag, outcome)."""
        out: list[tuple[Any, dict[str, Any]]] = []
        while not out:
            for pid, (fd, t0, tag) in list(self.running.items()):
                done, status, usage = os.wait4(pid, os.WNOHANG)
                hung = not done and time.perf_counter() - t0 > self.timeout
                if hung:
                    os.kill(pid, signal.SIGKILL)
                    _, status, usage = os.wait4(pid, 0)
                if not (done or hung):
                    continue
                del self.running[pid]
                with os.fdopen(fd) as fh:
                    text = "" if hung else fh.read()
                if hung:
                    outcome: dict[str, Any] = {"status": "hang"}
                elif text:
                    outcome = json.loads(text)
                else:
                    outcome = {"status": "traceback", "detail": f"child died ({status})"}
                outcome.update(seconds=time.perf_counter() - t0, rss_mb=usage.ru_maxrss / 1024)
                out.append((tag, outcome))
            if not out:
                time.sleep(0.01)
        return out

    def one(self, bag: Path, pairs: bool, recover: bool) -> dict[str, Any]:
        self.start(None, bag, pairs, recover)
        return self.finished()[0][1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bag", type=Path, action="append",
                        help="bag directories to damage (default: the shipped bags)")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds after which a case counts as a hang (default 60)")
    parser.add_argument("--jobs", type=int, default=1, help="cases run at once (default 1)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary last")
    args = parser.parse_args()
    bags = args.bag or sorted(p for p in (REPO / "bags").iterdir() if p.is_dir())
    sources = []
    for bag in bags:
        (mcap,) = sorted(bag.glob("*.mcap"))
        data = mcap.read_bytes()
        summary_start = struct.unpack_from("<Q", data, len(data) - 37 + 9)[0] or len(data) - 37
        sources.append((bag, mcap.name, data, chunk_fields(data), summary_start))
    import fuzzy_avoid.bag.pairs
    import fuzzy_avoid.bag.recovery  # noqa: F401 - loaded once, before the children fork

    rng = np.random.default_rng(args.seed)
    counts = dict.fromkeys(("ok", "traceback", "hang"), 0)
    kinds: dict[str, int] = {}
    slow: list[str] = []
    times: list[float] = []
    rss: list[float] = []
    failures: list[str] = []
    op_max: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench_fuzz_") as tmp:
        work = Path(tmp)
        pool = Children(args.jobs, args.timeout)
        base = []
        for bag, name, data, _fields, summary_start in sources:  # the undamaged baseline:
            shutil.copytree(bag, work / "base")  # reading the bag as it is, and recovering
            base.append(pool.one(work / "base", True, False))  # it killed after its data
            shutil.rmtree(work / "base")
            (work / "base").mkdir()
            (work / "base" / name).write_bytes(data[:summary_start])
            base.append(pool.one(work / "base", False, True))
            shutil.rmtree(work / "base")
        base_ops: dict[str, float] = {}
        for b in base:
            for op, seconds in b.get("op_s", {}).items():
                base_ops[op] = max(base_ops.get(op, 0.0), seconds)
        case, done = 0, 0
        while done < args.cases:
            while case < args.cases and len(pool.running) < args.jobs:
                bag, name, data, fields, summary_start = sources[case % len(sources)]
                kind, damaged = mutate(data, fields, summary_start, rng)
                kinds[kind] = kinds.get(kind, 0) + 1
                target = work / f"case{case}"
                target.mkdir()
                if (bag / "metadata.yaml").is_file():
                    shutil.copyfile(bag / "metadata.yaml", target / "metadata.yaml")
                (target / name).write_bytes(damaged)
                pool.start((case, kind, bag.name, target), target, case % 10 == 0,
                           case % 3 == 0)
                case += 1
            for (number, kind, bag_name, target), outcome in pool.finished():
                done += 1
                counts[outcome["status"]] += 1
                times.append(outcome["seconds"])
                rss.append(outcome["rss_mb"])
                label = f"case {number} ({kind}, {bag_name})"
                ops = outcome.get("op_s", {})
                for op, seconds in ops.items():
                    op_max[op] = max(op_max.get(op, 0.0), seconds)
                if outcome["status"] != "ok":
                    failures.append(f"{label}: {outcome['status']}: "
                                    f"{outcome.get('detail', '')}")
                elif outcome["rss_mb"] > TARGET_MB or any(
                        seconds > max(TARGET_S, SLOW_RATIO * base_ops.get(op, 0.0))
                        for op, seconds in ops.items()):
                    slow.append(f"{label}: {ops}, {outcome['rss_mb']:.0f} MB")
                with contextlib.suppress(OSError):
                    shutil.rmtree(target)
                if done % 100 == 0:
                    print(f"  {done} cases: {counts}", flush=True)
    base_s = max(b["seconds"] for b in base)
    base_mb = max(b["rss_mb"] for b in base)
    t = np.asarray(times) if times else np.zeros(1)
    m = np.asarray(rss) if rss else np.zeros(1)
    print(f"bench_fuzz: {args.cases} damaged copies of {', '.join(b.name for b in bags)} "
          f"(seed {args.seed}; {', '.join(f'{k} {v}' for k, v in sorted(kinds.items()))})")
    print(f"  outcomes: ok {counts['ok']}, tracebacks {counts['traceback']}, hangs "
          f"{counts['hang']} (target: 0 and 0)")
    print(f"  time per case (all its operations): median {np.median(t):.2f} s, max "
          f"{t.max():.2f} s; undamaged baseline {base_s:.2f} s; misses {len(slow)} (an "
          f"operation over {TARGET_S:g} s and {SLOW_RATIO:g}x its baseline, or a case over "
          f"{TARGET_MB:g} MB)")
    for op in sorted(op_max):
        ref = base_ops.get(op, 0.0)
        ratio = f", max/baseline {op_max[op] / ref:.2f}" if ref else ""
        print(f"  {op}: max {op_max[op]:.2f} s (target {TARGET_S:g} s); undamaged baseline "
              f"{ref:.2f} s{ratio}")
    print(f"  peak RSS per case: median {np.median(m):.0f} MB, max {m.max():.0f} MB (target "
          f"{TARGET_MB:g} MB); undamaged baseline {base_mb:.0f} MB, max/baseline "
          f"{m.max() / base_mb:.2f}")
    for line in failures[:20] + slow[:20]:
        print(f"  {line}")
    if args.json:
        print(json.dumps({"cases": args.cases, **counts, "slow": len(slow),
                          "max_s": float(t.max()), "max_rss_mb": float(m.max()),
                          "op_max_s": op_max, "baseline_s": base_s,
                          "baseline_rss_mb": base_mb}))
    return 1 if failures or slow else 0


if __name__ == "__main__":
    sys.exit(main())
