"""The raw side of teleop: every topic it records or shows, subscribed as serialized bytes
once a publisher appears (with the type and QoS that publisher offers), written to the bag
exactly as received and decoded only for the screen and the demonstrator.  Log times are
the receive times, or sim time when a ``/clock`` runs (:class:`~fuzzy_avoid.bag.recording.
LogClock`), so a bag of a simulation lines up with its header stamps."""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Any

from rclpy.node import Node
from rclpy.serialization import deserialize_message

from fuzzy_avoid.bag.metadata import TopicSpec
from fuzzy_avoid.bag.recording import LogClock, Topic, TopicTable, adapted_qos
from fuzzy_avoid.bag.writer import BagRecorder
from fuzzy_avoid.core.interfaces import CLOCK, CLOCK_TYPE
from fuzzy_avoid.errors import RecorderError
from fuzzy_avoid.ros.convert import message_class
from fuzzy_avoid.ros.qos import qos_from_dict, qos_to_dict


class TopicTap:
    """Raw subscriptions for a :class:`TopicTable`; ``recorder`` (set once open) gets the
    recorded topics' bytes, ``say`` the warnings, ``fail`` a recording error."""

    def __init__(self, node: Node, table: TopicTable, *, say: Callable[..., None],
                 fail: Callable[[str], None]) -> None:
        self.node = node
        self.table = table
        self.say = say
        self.fail = fail
        self.recorder: BagRecorder | None = None
        self.subscriptions: dict[str, Any] = {}
        self.classes: dict[str, Any] = {}
        #: Log times: sim time when a /clock runs as recording starts (bag.recording).
        self.log_clock = LogClock()
        self._warned_clock = False
        table.decode(CLOCK, CLOCK_TYPE, self._on_clock)

    def publisher_count(self, name: str) -> int:
        """Publishers of a topic the tap subscribes to (0 before it does)."""
        sub = self.subscriptions.get(name)
        return 0 if sub is None else int(sub.get_publisher_count())

    def discover(self) -> None:
        """Subscribe (raw) to every topic that now has publishers; record its offers."""
        for topic in self.table.pending():
            infos = self.node.get_publishers_info_by_topic(topic.name)
            if not infos:
                continue
            plan = self.table.plan(topic, [i.topic_type for i in infos])
            for text in plan.warnings:
                self.say(text, warn=True)
            if plan.msgtype is None:
                continue
            try:
                cls = message_class(plan.msgtype)
            except (ImportError, AttributeError, ValueError):
                warning = self.table.not_installed(topic, plan.msgtype)
                if warning:
                    self.say(warning, warn=True)
                continue
            offers = [qos_to_dict(i.qos_profile) for i in infos]
            if topic.record and self.recorder is not None and self.recorder.is_open:
                self.recorder.add_topic(TopicSpec(
                    topic.name, plan.msgtype, tuple(offers),
                    str(getattr(infos[0], "topic_type_hash", "") or ""),
                ))
            self.classes[topic.name] = cls
            self.subscriptions[topic.name] = self.node.create_subscription(
                cls, topic.name, partial(self._on_raw, topic),
                qos_from_dict(adapted_qos(offers)), raw=True)
            self.table.subscribed(topic, plan.msgtype)

    def _on_raw(self, topic: Topic, data: bytes, info: Any) -> None:
        received = int(info.get("received_timestamp") or time.time_ns())
        msg = None
        if topic.on_message is not None:
            try:
                msg = deserialize_message(data, self.classes[topic.name])
            except Exception:  # noqa: BLE001 -- a malformed message is only not shown
                msg = None
        if msg is not None and topic.name == CLOCK:
            self._on_clock(msg, received)  # the clock first: it stamps its own message
            msg = None
        if topic.record and self.recorder is not None and self.recorder.is_open:
            try:
                self.recorder.write(
                    topic.name, self._log_time(received), data,
                    publish_time_ns=int(info.get("source_timestamp") or received),
                    sequence=int(info.get("publication_sequence_number") or 0),
                )
            except RecorderError as exc:
                self.fail(str(exc))
                return
        if msg is not None and topic.on_message is not None:
            topic.on_message(msg, received)

    def _log_time(self, received: int) -> int:
        first = self.log_clock.mode is None
        t = self.log_clock.log_time(received, clock_present=first and
                                    self.node.count_publishers(CLOCK) > 0)
        if first:
            on = ("sim time (/clock)" if self.log_clock.mode == "sim" else
                  "the wall clock (no /clock)")
            self.say(f"recording log times on {on}")
        return t

    def _on_clock(self, msg: Any, received: int) -> None:
        stamp = msg.clock
        self.log_clock.clock(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec), received)
        if self.log_clock.mode == "wall" and not self._warned_clock:
            self._warned_clock = True
            self.say(f"{CLOCK} appeared after recording began: this bag keeps wall-clock log "
                     f"times (start the simulator first for sim-time log times)", warn=True)
        elif self.log_clock.went_back and not self._warned_clock:
            self._warned_clock = True
            self.say(f"{CLOCK} went back (a restarted simulator?): log times keep their "
                     f"order, not the new clock", warn=True)
