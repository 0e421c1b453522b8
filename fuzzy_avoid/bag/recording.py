"""What a recorder subscribes to, and with which QoS (ROS-free; ``ros2 bag record``'s rules).

A recording node (the ``teleop`` node) listens to two kinds of topics: those it records,
raw, and those it decodes for its own use (the screen, the demonstrator); a topic may be
both.  :class:`TopicTable` holds them and decides, when a topic's publishers appear, which
message type to subscribe with and what to warn about; :func:`adapted_qos` is the QoS that
``ros2 bag record`` requests for the publishers' offers.  The node only asks the ROS graph
and creates the subscriptions.  :class:`LogClock` gives each recorded message its log
time: the receive time, or sim time when a ``/clock`` runs.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

#: History depth of a recording subscription.
RECORD_DEPTH = 100


def adapted_qos(offers: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The subscription QoS (v9 policy names) for publishers offering ``offers``.

    Reliable only if every publisher is, transient-local only if every publisher is: a
    reliable subscription would not match a best-effort publisher, and a late-joining
    recorder still gets a latched topic's last message.
    """
    reliable = bool(offers) and all(o.get("reliability") == "reliable" for o in offers)
    latched = bool(offers) and all(o.get("durability") == "transient_local" for o in offers)
    return {"history": "keep_last", "depth": RECORD_DEPTH,
            "reliability": "reliable" if reliable else "best_effort",
            "durability": "transient_local" if latched else "volatile"}


@dataclass
class Topic:
    """One topic the node listens to: recorded, and/or decoded for the node's own use."""

    name: str  # fully resolved
    record: bool
    expected_type: str | None = None  # for decoded use
    on_message: Callable[[Any, int], None] | None = None  # (message, receive time ns)
    msgtype: str = ""  # the type subscribed with, once subscribed
    subscribed: bool = False
    warned: bool = False


@dataclass(frozen=True)
class Plan:
    """What to do about a topic whose publishers just appeared."""

    msgtype: str | None  # subscribe with this type; None: do not subscribe
    decode: bool  # hand decoded messages to the topic's ``on_message``
    warnings: tuple[str, ...] = ()


@dataclass
class TopicTable:
    """The topics of one node, by resolved name; see the module docstring."""

    topics: dict[str, Topic] = field(default_factory=dict)

    def record(self, names: Iterable[str]) -> None:
        """Record these (resolved) topics."""
        for name in names:
            self.topics.setdefault(name, Topic(name, True)).record = True

    def decode(self, name: str, msgtype: str, handler: Callable[[Any, int], None]) -> None:
        """Decode ``name`` (resolved), expected to be of ``msgtype``, for ``handler``."""
        topic = self.topics.setdefault(name, Topic(name, False))
        topic.expected_type = msgtype
        topic.on_message = handler

    def pending(self) -> list[Topic]:
        """The topics not subscribed to yet."""
        return [t for t in self.topics.values() if not t.subscribed]

    def plan(self, topic: Topic, types: Sequence[str]) -> Plan:
        """Decide how to subscribe to ``topic``, published with ``types`` (non-empty).

        Several types: the first in sorted order, with a warning.  A decoded topic of an
        unexpected type is not decoded (warned once) and only recorded, if it is recorded.
        """
        ordered = sorted(set(types))
        msgtype = ordered[0]
        warnings: list[str] = []
        if len(ordered) > 1 and not topic.warned:
            topic.warned = True
            warnings.append(f"topic {topic.name} is published with several types {ordered}; "
                            f"using {msgtype}")
        decode = topic.on_message is not None
        if topic.expected_type is not None and msgtype != topic.expected_type:
            if not topic.warned:
                topic.warned = True
                warnings.append(f"topic {topic.name} has type {msgtype}, expected "
                                f"{topic.expected_type}: not used for the view")
            topic.on_message = None
            decode = False
            if not topic.record:
                return Plan(None, False, tuple(warnings))
        return Plan(msgtype, decode, tuple(warnings))

    def not_installed(self, topic: Topic, msgtype: str) -> str | None:
        """The warning (once per topic) for a type whose Python class is not installed."""
        if topic.warned:
            return None
        topic.warned = True
        return f"topic {topic.name}: message type {msgtype} is not installed; not recorded"

    def subscribed(self, topic: Topic, msgtype: str) -> None:
        topic.msgtype = msgtype
        topic.subscribed = True

    def missing_recorded(self, has_publisher: Callable[[Topic], bool]) -> list[str]:
        """Recorded topics without a subscription or whose publisher is gone."""
        return [t.name for t in self.topics.values()
                if t.record and (not t.subscribed or not has_publisher(t))]


class LogClock:
    """Log times for a recording: wall-clock receive times, or sim time from ``/clock``.

    As ``ros2 bag record --use-sim-time``: when a ``/clock`` is present as the first message
    is written, the whole recording is on sim time (otherwise on the wall clock; the mode
    never changes within a bag, so log times stay comparable).  On sim time a message's
    log time is the clock value that was latest when the message was *received* plus the
    wall time since that value arrived (never beyond the clock's next step).  Everything
    is computed from receive times, not from the order in which the executor hands the
    messages over: an executor serves one subscription after another, so a clock value
    can be processed before the older scans still queued, and log times taken at
    processing time would put those scans after the command that answered them -- the
    pair rule would then pair the command with the wrong scan.  Messages received before
    the first clock value count from 0.  A clock that goes back (a restarted simulator) is
    followed only in order (times keep increasing); :attr:`went_back` says it happened.
    """

    #: Clock samples kept for messages that are processed late.
    HISTORY = 1024

    def __init__(self) -> None:
        #: "sim" or "wall" once the first message is stamped, else None.
        self.mode: str | None = None
        self.went_back = False
        self._walls: list[int] = []  # receive times of the clock samples, sorted
        self._sims: list[int] = []   # their sim times, non-decreasing
        self._first_wall = 0
        self._out_t, self._out_wall = -1, -1  # the latest log time handed out, received at

    @property
    def heard(self) -> bool:
        """Whether a clock value has arrived."""
        return bool(self._walls)

    def clock(self, sim_ns: int, wall_ns: int) -> None:
        """A ``/clock`` message of ``sim_ns`` arrived (was received) at ``wall_ns``."""
        sim_ns, wall_ns = int(sim_ns), int(wall_ns)
        k = bisect.bisect_right(self._walls, wall_ns)
        if k > 0 and sim_ns < self._sims[k - 1]:
            self.went_back = True  # continue from the last value, at the wall clock's pace
            sim_ns = self._sims[k - 1] + max(1, wall_ns - self._walls[k - 1])
        if k < len(self._sims) and sim_ns > self._sims[k]:
            sim_ns = self._sims[k]  # a late sample never overtakes a newer one
        if wall_ns > self._out_wall and sim_ns <= self._out_t:
            sim_ns = self._out_t + 1  # nor falls behind a log time already handed out
        self._walls.insert(k, wall_ns)
        self._sims.insert(k, sim_ns)
        if len(self._walls) > 2 * self.HISTORY:
            del self._walls[:-self.HISTORY], self._sims[:-self.HISTORY]

    def log_time(self, wall_ns: int, clock_present: bool) -> int:
        """The log time of a message received at ``wall_ns``; ``clock_present`` decides
        the mode at the first call."""
        wall_ns = int(wall_ns)
        if self.mode is None:
            self.mode = "sim" if clock_present or self._walls else "wall"
            self._first_wall = min([wall_ns, *self._walls[:1]])
        if self.mode == "wall":
            return wall_ns
        k = bisect.bisect_right(self._walls, wall_ns) - 1
        if k < 0:  # before the first clock value: from 0, below that value
            t = max(0, wall_ns - self._first_wall)
            return min(t, self._sims[0] - 1) if self._sims and self._sims[0] > 0 else t
        since = wall_ns - self._walls[k]
        step = self._step_after(k)
        if step is not None:  # squeezed below the next step, strictly increasing in since
            since = since * step // (since + step + 1)
        t = self._sims[k] + since
        if t > self._out_t:
            self._out_t, self._out_wall = t, wall_ns
        return t

    def _step_after(self, k: int) -> int | None:
        """The sim time from sample ``k`` to the next (known, or as the last step was)."""
        for j in range(k + 1, len(self._sims)):
            if self._sims[j] > self._sims[k]:
                return self._sims[j] - self._sims[k]
        for j in range(k, 0, -1):
            if self._sims[j] > self._sims[j - 1]:
                return self._sims[j] - self._sims[j - 1]
        return None


__all__ = ["RECORD_DEPTH", "LogClock", "Plan", "Topic", "TopicTable", "adapted_qos"]
