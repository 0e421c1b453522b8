"""Live demonstrations: supervised learning on-line from whatever drives the robot (ROS-free).

The paper's coarse phase as it learned it (§V-A: "at each configuration a training data
pair is composed and the fuzzy system is trained" while the operator drives), for the
``trainer`` node's ``demonstrations:=live``:

* :class:`LivePairer` applies the §IV pair rule of the bags
  (:func:`fuzzy_avoid.core.pairing.pair_commands`) to a *stream* of sonar readings and
  commands, each with its log time (the time it was received: the very number the
  trainer writes into the bag it records, so ``train-sl`` on that bag finds the same
  pairs).  A command is paired once ``settle`` seconds of log time have passed after it:
  an executor may hand over a reading received just before a command after the
  command, and the pair rule looks at log times, not at the order of the callbacks.
  Pairs come out in log-time order, as ``read_pairs`` gives them.
* :class:`LiveSupervised` trains each pair as it comes by the on-line GDRFPA scheme of
  :func:`fuzzy_avoid.core.supervised.train_online` (the same :class:`~fuzzy_avoid.core.
  supervised.Learner`, the same per-pair descent), so a live session and ``train-sl`` on
  its bag from the same start learn the same rule base.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from fuzzy_avoid.core.constants import SONAR_COUNT, TIME_STEP
from fuzzy_avoid.core.pairing import (
    MAX_AGE_STEPS,
    SKIP_REASONS,
    Commands,
    Pairs,
    SonarReadings,
    pair_commands,
)
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.supervised import Learner, Settings
from fuzzy_avoid.errors import InputError

#: Default settle time (s of log time) before a command is paired.
SETTLE = 0.25
#: Readings kept per sonar beyond what the pair rule can still use (s of log time): a
#: command handed over later than its settle time still finds its scan.
HISTORY = 2.0
#: The skip reasons a live pairer counts (every reason of the pair rule but the bag
#: reader's own ``undecodable``, which the node counts as ``undecodable`` commands).
LIVE_SKIPS = tuple(k for k in SKIP_REASONS)
#: What pairing no command gives.
_NO_PAIRS = Pairs(d=np.empty((0, 5)), y2d=np.empty(0), times=np.empty(0, dtype=np.int64),
                  skipped={}, clipped=0)


class LivePairer:
    """The §IV pair rule on a stream of readings and commands (module docstring).

    Times are integer nanoseconds of one clock (the node's receive times).  ``reading``
    and ``command`` store; :meth:`due` pairs every command older than ``settle``,
    :meth:`flush` every command (at a switch or the end).
    """

    def __init__(self, time_step: float = TIME_STEP, settle: float = SETTLE) -> None:
        if not (math.isfinite(time_step) and time_step > 0):
            raise InputError(f"time_step must be a positive number of seconds, got {time_step}")
        if not (math.isfinite(settle) and settle >= 0):
            raise InputError(f"settle must be >= 0 s, got {settle}")
        self.time_step = float(time_step)
        self.settle_ns = round(settle * 1e9)
        self.keep_ns = round((MAX_AGE_STEPS * time_step + HISTORY) * 1e9)
        self._readings: list[deque[tuple[int, float, bool]]] = [
            deque() for _ in range(SONAR_COUNT)]
        self._commands: deque[tuple[int, float, bool]] = deque()
        self.commands = 0
        self.pairs = 0
        self.clipped = 0
        self.skipped: dict[str, int] = dict.fromkeys(LIVE_SKIPS, 0)

    def reading(self, index: int, t_ns: int, value: float, decoded: bool = True) -> None:
        """Sonar ``index`` (0-based) read ``value`` (m, REP 117) at log time ``t_ns``;
        ``decoded`` False: the message could not be read (an unusable reading)."""
        if not 0 <= index < SONAR_COUNT:
            raise IndexError(f"sonar index {index} outside 0..{SONAR_COUNT - 1}")
        self._readings[index].append((int(t_ns), float(value) if decoded else math.nan,
                                      bool(decoded)))

    def command(self, t_ns: int, linear_x: float, angular_z: float) -> None:
        """A command (m/s, rad/s) at log time ``t_ns``."""
        self.commands += 1
        x, z = float(linear_x), float(angular_z)
        self._commands.append((int(t_ns), z, x == 0.0 and z == 0.0))

    def undecodable(self) -> None:
        """A command message that could not be read (counted, as the bag reader does)."""
        self.commands += 1
        self.skipped["undecodable"] += 1

    @property
    def waiting(self) -> int:
        """Commands not paired yet."""
        return len(self._commands)

    def due(self, now_ns: int) -> Pairs:
        """Pair the commands at least ``settle`` older than ``now_ns``, in log-time order."""
        return self._pair(int(now_ns) - self.settle_ns)

    def flush(self) -> Pairs:
        """Pair every command still waiting."""
        return self._pair(None)

    def _pair(self, until_ns: int | None) -> Pairs:
        ready = sorted(self._commands, key=lambda c: c[0])
        if until_ns is not None:
            ready = [c for c in ready if c[0] <= until_ns]
        if not ready:
            self._trim(until_ns)
            return _NO_PAIRS
        taken = {id(c) for c in ready}
        self._commands = deque(c for c in self._commands if id(c) not in taken)
        sonars = {}
        for k, history in enumerate(self._readings):
            if history:
                t, v, ok = zip(*history, strict=True)
                sonars[k + 1] = SonarReadings(np.asarray(t, dtype=np.int64),
                                              np.asarray(v, dtype=np.float64),
                                              np.asarray(ok, dtype=bool))
        cmds = Commands(np.asarray([c[0] for c in ready], dtype=np.int64),
                        np.asarray([c[1] for c in ready], dtype=np.float64),
                        np.asarray([c[2] for c in ready], dtype=bool))
        pairs = pair_commands(sonars, cmds, self.time_step)
        for reason, count in pairs.skipped.items():
            self.skipped[reason] += count
        self.pairs += len(pairs.y2d)
        self.clipped += pairs.clipped
        self._trim(until_ns)
        return pairs

    def _trim(self, until_ns: int | None) -> None:
        """Forget readings no command still to come can pair with."""
        newest = max((h[-1][0] for h in self._readings if h), default=None)
        if newest is None:
            return
        oldest_waiting = min((c[0] for c in self._commands), default=None)
        horizon = newest if until_ns is None else min(newest, until_ns)
        if oldest_waiting is not None:
            horizon = min(horizon, oldest_waiting)
        cutoff = horizon - self.keep_ns
        for history in self._readings:
            # keep the latest reading before the cutoff too: it is the one a command
            # right after the cutoff would pair with, if it is recent enough
            while len(history) > 1 and history[1][0] <= cutoff:
                history.popleft()

    def summary(self) -> dict[str, Any]:
        """JSON-able counts: commands, pairs, skips by reason, clipped."""
        return {"commands": self.commands, "pairs": self.pairs, "clipped": self.clipped,
                "skipped": dict(self.skipped)}

    def restore(self, summary: Mapping[str, Any]) -> None:
        """Continue the counts of :meth:`summary` (a resumed session)."""
        self.commands = int(summary.get("commands", 0))
        self.pairs = int(summary.get("pairs", 0))
        self.clipped = int(summary.get("clipped", 0))
        for reason, count in dict(summary.get("skipped", {})).items():
            if reason in self.skipped:
                self.skipped[reason] = int(count)


class LiveSupervised:
    """On-line GDRFPA from ``rule_base`` on live pairs: breakpoints and steering centres.

    The speed centres are not touched (demonstrations carry no speed target), as in
    :func:`fuzzy_avoid.core.supervised.train_online`.
    """

    def __init__(self, rule_base: RuleBase, settings: Settings | None = None) -> None:
        self.start = rule_base
        self.settings = settings or Settings()
        self.learner = Learner(rule_base.breakpoints, rule_base.steer, settings=self.settings)
        self.trained = 0
        self.iterations = 0
        self.converged = 0

    def train(self, d: np.ndarray, y2d: np.ndarray) -> int:
        """Train pairs (d (N, 5) m, y2d (N,) rad) in order; returns how many."""
        for dm, ym in zip(np.asarray(d, dtype=np.float64).reshape(-1, 5),
                          np.asarray(y2d, dtype=np.float64).reshape(-1), strict=True):
            result = self.learner.train_pair(dm, float(ym))
            self.iterations += result.iterations
            self.converged += int(result.converged)
            self.trained += 1
        return len(np.asarray(y2d).reshape(-1))

    def rulebase(self, provenance: Mapping[str, Any] | None = None) -> RuleBase:
        """The rule base learned so far: the start's with the learned breakpoints and
        steering centres; ``provenance`` goes on top of the start's."""
        prov = dict(self.start.provenance)
        prov.update(provenance or {})
        return self.start.replace(breakpoints=self.learner.breakpoints,
                                  steer=self.learner.steer, provenance=prov)

    def summary(self) -> dict[str, Any]:
        """JSON-able figures of the descent."""
        return {"pairs_trained": self.trained, "iterations": self.iterations,
                "converged": self.converged}


__all__ = ["HISTORY", "LIVE_SKIPS", "SETTLE", "LivePairer", "LiveSupervised"]
