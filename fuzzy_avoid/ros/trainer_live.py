"""The ``trainer``'s live demonstrations over ROS: what drives the robot, heard and recorded.

While the trainer learns from live demonstrations (:mod:`fuzzy_avoid.training.live`) it
drives nothing; :class:`LiveTap` listens:

* to the 24 sonar topics and to ``cmd_vel``, *raw* (the CDR bytes as received), so that each
  message's log time is the middleware's receive time -- the time the pair rule orders
  readings and commands by, whatever order the executor hands them over in;
* to ``cmd_vel`` as ``geometry_msgs/msg/Twist``, or ``TwistStamped`` with ``stamped:=true``
  (our teleop, teleop_twist_keyboard, a joystick): the type of the trainer's own commands,
  since one DDS participant has one type per topic, and the robot takes one type anyway.
  A publisher of the other command type is named in one warning ("give both the same
  'stamped'"), a publisher of any other type too, and neither is used.  Our own publisher
  is not a demonstrator;
* and records every message it learns from into one rosbag2/MCAP bag per live phase
  (:class:`fuzzy_avoid.bag.writer.BagRecorder`, crash-safe): ``RECORD/live_001``,
  ``live_002``, ...  ``fuzzy-avoid train-sl`` on that bag pairs exactly what the trainer
  paired.  A recording that fails (a full disk) says so once and stops; learning goes on.

Messages are handed to the :class:`~fuzzy_avoid.training.online.OnlineTrainer` as (sonar,
receive time, value) and (receive time, linear.x, angular.z); :meth:`LiveTap.tick` pairs and
trains those old enough.  While the trainer is paused nothing is recorded or learned.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any, cast

from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Range

from fuzzy_avoid.bag.metadata import TopicSpec
from fuzzy_avoid.bag.recording import adapted_qos
from fuzzy_avoid.bag.writer import BagRecorder, default_custom_data
from fuzzy_avoid.core.interfaces import CMD_VEL, RANGE_TYPE, TWIST_STAMPED_TYPE, TWIST_TYPE
from fuzzy_avoid.errors import RecorderError
from fuzzy_avoid.ros.convert import message_class
from fuzzy_avoid.ros.qos import SENSOR_SUB_QOS, qos_from_dict, qos_to_dict
from fuzzy_avoid.training.online import OnlineTrainer

#: The message types a demonstration's cmd_vel may have.
COMMAND_TYPES = (TWIST_TYPE, TWIST_STAMPED_TYPE)
#: How often cmd_vel's publishers are looked up (s).
DISCOVERY_PERIOD = 0.5
#: The node name the graph gives an endpoint before its node is discovered.
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
#: Name prefix of the bags (``live_001``, ...).
BAG_PREFIX = "live_"


def next_bag(directory: Path) -> Path:
    """The first free ``live_NNN`` under ``directory`` (after the highest one there)."""
    used = [int(p.name[len(BAG_PREFIX):]) for p in directory.glob(f"{BAG_PREFIX}*")
            if p.name[len(BAG_PREFIX):].isdigit()] if directory.is_dir() else []
    return directory / f"{BAG_PREFIX}{max(used, default=0) + 1:03d}"


class LiveTap:
    """Raw sonar and cmd_vel subscriptions plus a bag for each live phase (module docstring).

    ``trainer()`` gives the trainer to feed; ``paused()`` whether to drop what arrives;
    ``say(text, warn)`` logs.
    """

    def __init__(self, node: Node, trainer: Callable[[], OnlineTrainer], *,
                 sonar_topics: Sequence[str], record: Path, compression: str,
                 paused: Callable[[], bool], say: Callable[[str, bool], None],
                 custom_data: dict[str, str], stamped: bool = False) -> None:
        self.node = node
        self.trainer = trainer
        self.sonar_topics = tuple(node.resolve_topic_name(t) for t in sonar_topics)
        self.cmd_topic = node.resolve_topic_name(CMD_VEL)
        self.record = record
        self.compression = compression
        self.paused = paused
        self.say = say
        self.custom_data = custom_data
        self.recorder: BagRecorder | None = None
        self.bags: list[str] = []
        self.active = False
        #: The type of cmd_vel: the trainer's own (``stamped``), as one DDS participant has
        #: one type per topic.
        self.cmd_type = TWIST_STAMPED_TYPE if stamped else TWIST_TYPE
        self._cmd_class: Any = message_class(self.cmd_type)
        self._subs: list[Any] = []
        self._cmd_sub: Any = None
        self._warned: set[tuple[str, str]] = set()
        self._own = (node.get_name(), node.get_namespace())
        self.messages = 0
        self._discovery = node.create_timer(DISCOVERY_PERIOD, self.discover)
        self._discovery.cancel()

    # -- a live phase -------------------------------------------------------------------------

    def start(self) -> Path:
        """Open the phase's bag and listen; RecorderError if the bag cannot be created."""
        if self.active and self.recorder is not None:
            return self.recorder.path
        recorder = BagRecorder(next_bag(self.record), compression=self.compression,
                               custom_data=default_custom_data(self.custom_data))
        recorder.open()
        self.recorder = recorder
        self.bags.append(str(recorder.path))
        self.active = True
        self._subs = [self.node.create_subscription(Range, topic, partial(self._on_sonar, k),
                                                    SENSOR_SUB_QOS, raw=True)
                      for k, topic in enumerate(self.sonar_topics)]
        self._discovery.reset()
        self.discover()
        return recorder.path

    def stop(self) -> str | None:
        """Stop listening and close the bag; the recorder's error, if it had one."""
        if not self.active:
            return None
        self.active = False
        self._discovery.cancel()
        for sub in [*self._subs, *([self._cmd_sub] if self._cmd_sub is not None else [])]:
            self.node.destroy_subscription(sub)
        self._subs, self._cmd_sub = [], None
        return self._close_recorder()

    def _close_recorder(self) -> str | None:
        rec, self.recorder = self.recorder, None
        if rec is None:
            return None
        try:
            rec.close()
        except RecorderError as exc:
            return str(exc)
        return str(rec.error) if rec.error is not None else None

    def tick(self) -> int:
        """Pair and learn the commands old enough; flush the bag when due; the pairs."""
        if not self.active:
            return 0
        learned = self.trainer().learn_due(time.time_ns())
        if self.recorder is not None:
            try:
                self.recorder.tick()
            except RecorderError as exc:
                self._recording_failed(exc)
        return learned

    # -- discovery ----------------------------------------------------------------------------

    def discover(self) -> None:
        """Subscribe to cmd_vel once a demonstrator publishes it; name the others."""
        if not self.active:
            return
        # (a publisher whose node is not discovered yet is looked at next time: it may be
        # our own)
        infos = [i for i in self.node.get_publishers_info_by_topic(self.cmd_topic)
                 if (i.node_name, i.node_namespace) != self._own
                 and i.node_name != UNKNOWN_NODE]
        for info in infos:
            who = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            if info.topic_type in COMMAND_TYPES and info.topic_type != self.cmd_type:
                self._warn_once(
                    (who, info.topic_type),
                    f"{self.cmd_topic}: {who} publishes {info.topic_type}, but this trainer's "
                    f"cmd_vel is {self.cmd_type} (stamped:="
                    f"{str(self.cmd_type == TWIST_STAMPED_TYPE).lower()}): its commands are "
                    f"not learned from; give both the same 'stamped'")
            elif info.topic_type not in COMMAND_TYPES:
                self._warn_once(
                    (who, info.topic_type),
                    f"{self.cmd_topic}: {who} publishes {info.topic_type}; live "
                    f"demonstrations take {TWIST_TYPE} or {TWIST_STAMPED_TYPE}: ignored")
        demonstrators = [i for i in infos if i.topic_type == self.cmd_type]
        if self._cmd_sub is not None or not demonstrators:
            return
        offers = [qos_to_dict(i.qos_profile) for i in demonstrators]
        if self.recorder is not None and self.recorder.is_open:
            self._add_topic(self.cmd_topic, self.cmd_type, offers)
        self._cmd_sub = self.node.create_subscription(
            self._cmd_class, self.cmd_topic, cast(Any, self._on_cmd),
            qos_from_dict(adapted_qos(offers)), raw=True)
        names = sorted({i.node_name for i in demonstrators})
        self.say(f"live demonstrations: learning from {self.cmd_type} on {self.cmd_topic} "
                 f"({', '.join(names)})", False)

    @property
    def heard_commands(self) -> bool:
        """Whether a demonstrator's cmd_vel is subscribed (in this live phase)."""
        return self._cmd_sub is not None

    def _warn_once(self, key: tuple[str, str], text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.say(text, True)

    # -- messages -----------------------------------------------------------------------------

    def _on_sonar(self, index: int, data: bytes, info: Any) -> None:
        if not self.active or self.paused():
            return
        received = int(info.get("received_timestamp") or time.time_ns())
        try:
            value, decoded = float(deserialize_message(data, Range).range), True
        except Exception:  # noqa: BLE001 -- an unreadable reading is an unusable one
            value, decoded = math.nan, False
        self._write(self.sonar_topics[index], RANGE_TYPE, received, data, info)
        self.trainer().reading(index, received, value, decoded)

    def _on_cmd(self, data: bytes, info: Any) -> None:
        if not self.active or self.paused():
            return
        received = int(info.get("received_timestamp") or time.time_ns())
        self._write(self.cmd_topic, self.cmd_type, received, data, info)
        trainer = self.trainer()
        try:
            msg = deserialize_message(data, self._cmd_class)
            twist = msg.twist if self.cmd_type == TWIST_STAMPED_TYPE else msg
            x, z = float(twist.linear.x), float(twist.angular.z)
        except Exception:  # noqa: BLE001 -- counted, as the bag reader counts it
            if trainer.pairer is not None:
                trainer.pairer.undecodable()
            return
        self.messages += 1
        trainer.command(received, x, z)

    def _write(self, topic: str, msgtype: str, received: int, data: bytes, info: Any) -> None:
        rec = self.recorder
        if rec is None or not rec.is_open:
            return
        try:
            if topic not in rec.topics:
                offers = [qos_to_dict(i.qos_profile)
                          for i in self.node.get_publishers_info_by_topic(topic)
                          if i.topic_type == msgtype]
                self._add_topic(topic, msgtype, offers)
            rec.write(topic, received, data,
                      publish_time_ns=int(info.get("source_timestamp") or received),
                      sequence=int(info.get("publication_sequence_number") or 0))
        except RecorderError as exc:
            self._recording_failed(exc)

    def _add_topic(self, topic: str, msgtype: str, offers: list[dict[str, Any]]) -> None:
        assert self.recorder is not None
        self.recorder.add_topic(TopicSpec(topic, msgtype, tuple(offers)))

    def _recording_failed(self, exc: RecorderError) -> None:
        rec = self.recorder
        where = rec.path if rec is not None else self.record
        self.say(f"recording the live demonstrations failed: {exc}; the bag {where} keeps what "
                 f"was written before, learning goes on without recording", True)
        if rec is not None:
            rec.abort()
        self.recorder = None

    def close(self) -> str | None:
        """At shutdown: stop listening, close the bag."""
        error = self.stop()
        self.node.destroy_timer(self._discovery)
        return error


__all__ = ["BAG_PREFIX", "COMMAND_TYPES", "LiveTap", "next_bag"]
