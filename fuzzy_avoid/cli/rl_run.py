"""What both recipes of ``train-rl`` do around their training loop: stop cleanly on SIGINT or
SIGTERM, and write the run out -- the checkpoint first, so whatever happens to the rule
base the run is kept, then the rule base, each failure said once with how to recover."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.errors import RuleBaseFileError
from fuzzy_avoid.files.rulebase_json import save_rulebase


class Stop:
    """The signal that asked the run to stop (0: none yet)."""

    def __init__(self) -> None:
        self.signal = 0

    def __bool__(self) -> bool:
        return bool(self.signal)


@contextmanager
def stop_on_signals() -> Iterator[Stop]:
    """A :class:`Stop` set by SIGINT or SIGTERM while the block runs (the loop polls it and
    ends at the next step, so the run is saved, not lost); the handlers before are restored."""
    stop = Stop()

    def _on_signal(signum: int, _frame: FrameType | None) -> None:
        stop.signal = signum

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def save_checkpoint(save: Callable[[Path], object], ckpt: Path) -> OSError | None:
    """Write the checkpoint; the error, if it could not be written."""
    try:
        save(ckpt)
    except OSError as exc:
        return exc
    return None


def write_rulebase(rb: RuleBase, out: Path, ckpt: Path, steps: int,
                   ckpt_error: OSError | None) -> bool:
    """Write the learned rule base; on failure say why and how to recover it from the
    checkpoint (or that the run is lost when that could not be written either)."""
    try:
        save_rulebase(rb, out)
    except (RuleBaseFileError, OSError) as exc:
        why = exc if isinstance(exc, RuleBaseFileError) else (exc.strerror or exc)
        if ckpt_error is not None:
            print(f"train-rl: could not write {out} ({why}) nor the checkpoint {ckpt} "
                  f"({ckpt_error.strerror or ckpt_error}): the run is lost", file=sys.stderr)
        else:
            print(f"train-rl: could not write {out}: {why}\n"
                  f"train-rl: the run is kept in the checkpoint {ckpt} (step {steps}); write "
                  f"its rule base elsewhere with: fuzzy-avoid train-rl --resume {ckpt} "
                  f"--steps {steps} -o NEW.json", file=sys.stderr)
        return False
    if ckpt_error is not None:
        print(f"train-rl: wrote {out}, but could not write the checkpoint {ckpt} "
              f"({ckpt_error.strerror or ckpt_error}): this run cannot be resumed",
              file=sys.stderr)
    return True


def say_interrupted(stop: Stop, steps: int, ckpt: Path, target: int) -> int:
    """After a signal: how to continue, and the exit status (128 + the signal)."""
    print(f"train-rl: interrupted at step {steps}; continue with: fuzzy-avoid train-rl "
          f"--resume {ckpt} --steps {target}", file=sys.stderr)
    return 128 + stop.signal  # 130 after SIGINT, 143 after SIGTERM


__all__ = ["Stop", "save_checkpoint", "say_interrupted", "stop_on_signals", "write_rulebase"]
