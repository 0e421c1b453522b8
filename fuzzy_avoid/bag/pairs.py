"""Demonstration pairs out of bags: decode the sonar and command messages, apply §IV's rule.

:func:`read_pairs` turns bags into the supervised-learning pairs of the paper's §IV with
:func:`fuzzy_avoid.core.pairing.pair_commands` (the rule, and why a command may give no
pair, is documented there).  Topics are recognised by name suffix (``.../sonar/sNN`` and
``.../cmd_vel``), so bags recorded in a namespace work; each namespace that has both is
paired on its own.  Commands may be ``geometry_msgs/msg/Twist`` or ``TwistStamped`` (what a
node with ``stamped:=true`` publishes; its ``twist`` is read, the header is not: the log
time orders commands and readings as for Twist).  Every problem with a bag raises
:class:`~fuzzy_avoid.errors.BagError` with one line naming the path.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.bag.reader import BagInfo, BagMessage, Decoder, open_bag
from fuzzy_avoid.bag.text import shown_text
from fuzzy_avoid.core.constants import GROUP_COUNT, TIME_STEP
from fuzzy_avoid.core.interfaces import (
    CMD_VEL,
    RANGE_TYPE,
    TWIST_STAMPED_TYPE,
    TWIST_TYPE,
    sonar_index_of_topic,
)
from fuzzy_avoid.core.pairing import (
    FRONT_SONARS,
    MAX_AGE_STEPS,
    SKIP_REASONS,
    Commands,
    SonarReadings,
    pair_commands,
)
from fuzzy_avoid.errors import BagError, InputError

FloatArray = NDArray[np.float64]
#: The message types a ``cmd_vel`` topic may have.
CMD_TYPES = (TWIST_TYPE, TWIST_STAMPED_TYPE)
_CMD_TYPES_TEXT = f"{TWIST_TYPE} or {TWIST_STAMPED_TYPE}"


@dataclass(frozen=True)
class PairSet:
    """Training pairs (d, y2d) from one or more bags, in bag order then log-time order.

    ``d`` (N, 5) in metres, ``y2d`` (N,) steering per step in rad, ``log_time_ns`` (N,)
    the command's log time, ``source`` (N,) index into ``bags``.  ``skipped`` counts the
    commands that gave no pair, by reason (:data:`SKIP_REASONS`, all keys present);
    ``per_bag`` has, per bag, ``commands``, ``pairs``, ``clipped`` and the skip counts.
    ``clipped`` counts pairs whose y2d was clipped to ±0.5236 rad.
    """

    d: FloatArray
    y2d: FloatArray
    log_time_ns: NDArray[np.int64]
    source: NDArray[np.intp]
    bags: tuple[str, ...]
    skipped: dict[str, int]
    per_bag: dict[str, dict[str, int]]
    clipped: int = 0
    warnings: tuple[str, ...] = ()
    time_step: float = TIME_STEP

    def __len__(self) -> int:
        return int(self.d.shape[0])

    def summary(self) -> str:
        """One line: pairs, commands, skips by reason, clipped, incomplete bags."""
        commands = sum(v.get("commands", 0) for v in self.per_bag.values())
        skips = ", ".join(f"{k} {v}" for k, v in self.skipped.items() if v) or "none"
        text = (
            f"{len(self)} pairs from {commands} cmd_vel messages in {len(self.bags)} bag(s); "
            f"skipped: {skips}; y2d clipped: {self.clipped}"
        )
        if self.warnings:
            text += f"; {len(self.warnings)} warning(s)"
        return text


def _is_cmd_vel(topic: str) -> str | None:
    """Namespace prefix of a ``.../cmd_vel`` topic (e.g. '/', '/robot1/'), else None."""
    if topic == CMD_VEL:
        return ""
    if topic.endswith("/" + CMD_VEL):
        return topic[: -len(CMD_VEL)]
    return None


def _sonar_prefix(topic: str) -> tuple[str, int] | None:
    k = sonar_index_of_topic(topic)
    if k is None:
        return None
    return topic[: -len(f"sonar/s{k:02d}")], k


@dataclass
class _Namespace:
    cmd_topic: str
    sonars: dict[int, str]  # sonar index -> topic


def _namespaces(info: BagInfo) -> list[_Namespace]:
    """Namespaces with both sonars and cmd_vel; BagError naming what is missing or wrong."""
    try:
        return _find_namespaces(info)
    except BagError as exc:
        if info.complete:
            raise
        # An incomplete bag may have lost the topics with its last chunk: say so.
        raise BagError(f"{exc.args[0]} ({info.warnings[0].split(': ', 1)[-1]})") from None


def _find_namespaces(info: BagInfo) -> list[_Namespace]:
    path = info.path
    sonar_topics: dict[str, dict[int, str]] = defaultdict(dict)
    cmd_topics: dict[str, str] = {}
    for name, t in info.topics.items():
        s = _sonar_prefix(name)
        if s is not None:
            if t.msgtype != RANGE_TYPE:
                raise BagError(f"{path}: topic {shown_text(name)} has type "
                               f"{shown_text(t.msgtype)}, expected {RANGE_TYPE}")
            sonar_topics[s[0]][s[1]] = name
            continue
        prefix = _is_cmd_vel(name)
        if prefix is not None:
            if t.msgtype not in CMD_TYPES:
                raise BagError(f"{path}: topic {shown_text(name)} has type "
                               f"{shown_text(t.msgtype)}, expected "
                               f"{_CMD_TYPES_TEXT}")
            cmd_topics[prefix] = name
    if not sonar_topics:
        raise BagError(
            f"{path}: no sonar topics (…/sonar/s01..s24, {RANGE_TYPE}); "
            f"topics in the bag: {info.topics_text()}"
        )
    if not cmd_topics:
        raise BagError(
            f"{path}: no cmd_vel topic ({_CMD_TYPES_TEXT}); topics in the bag: "
            f"{info.topics_text()}"
        )
    spaces = []
    for prefix in sorted(set(sonar_topics) & set(cmd_topics)):
        sonars = sonar_topics[prefix]
        missing = [f"s{k:02d}" for k in FRONT_SONARS if k not in sonars]
        if missing:
            raise BagError(
                f"{path}: sonar topics {shown_text(prefix)}sonar/{{{','.join(missing)}}} are "
                f"missing (the five groups need s01..s15)"
            )
        spaces.append(_Namespace(cmd_topics[prefix], sonars))
    if not spaces:
        raise BagError(
            f"{path}: no namespace has both sonar and cmd_vel topics "
            f"(sonars under {shown_text(sorted(sonar_topics))}, cmd_vel under "
            f"{shown_text(sorted(cmd_topics))}); "
            f"topics in the bag: {info.topics_text()}"
        )
    return spaces


def read_pairs(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    *,
    time_step: float = TIME_STEP,
) -> PairSet:
    """Training pairs from one or more bags (see the module docstring for the rule).

    Raises :class:`BagError` naming the first bad bag.  Incomplete bags are used as far
    as they were recovered; their warnings are in ``PairSet.warnings``.
    """
    if not math.isfinite(time_step) or time_step <= 0:
        raise InputError(f"time_step must be a positive number of seconds, got {time_step}")
    seq = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    if not seq:
        raise BagError("no bags given")
    decoder = Decoder()
    ds, ys, ts, srcs = [], [], [], []
    skipped = dict.fromkeys(SKIP_REASONS, 0)
    per_bag: dict[str, dict[str, int]] = {}
    warnings: list[str] = []
    clipped = 0
    for index, p in enumerate(seq):
        info, messages = open_bag(p)
        warnings.extend(info.warnings)
        spaces = _namespaces(info)
        wanted = [sp.cmd_topic for sp in spaces] + [t for sp in spaces for t in sp.sonars.values()]
        d, y, t, counts = _pairs_of_bag(info, messages(wanted), spaces, decoder, time_step)
        key = str(info.path)
        if key in per_bag:
            key = f"{key} #{index}"
        per_bag[key] = counts
        for reason in SKIP_REASONS:
            skipped[reason] += counts[reason]
        clipped += counts["clipped"]
        ds.append(d)
        ys.append(y)
        ts.append(t)
        srcs.append(np.full(len(y), index, dtype=np.intp))
    return PairSet(
        d=np.concatenate(ds) if ds else np.empty((0, GROUP_COUNT)),
        y2d=np.concatenate(ys),
        log_time_ns=np.concatenate(ts).astype(np.int64),
        source=np.concatenate(srcs),
        bags=tuple(per_bag),
        skipped=skipped,
        per_bag=per_bag,
        clipped=clipped,
        warnings=tuple(warnings),
        time_step=time_step,
    )


def _pairs_of_bag(
    info: BagInfo,
    msgs: Iterator[BagMessage],
    spaces: list[_Namespace],
    decoder: Decoder,
    time_step: float,
) -> tuple[FloatArray, FloatArray, NDArray[np.int64], dict[str, int]]:
    """Decode the paired topics of one bag and apply the pair rule per namespace.

    A sonar message that cannot be deserialised stays in the drive as an undecodable
    reading (a command whose latest group reading it is gives no pair); a command that
    cannot be deserialised is counted as ``undecodable``.
    """
    sonar_of: dict[str, tuple[int, int]] = {}  # topic -> (namespace, sonar index)
    cmd_of: dict[str, tuple[int, str]] = {}  # topic -> (namespace, message type)
    for n, sp in enumerate(spaces):
        cmd_of[sp.cmd_topic] = (n, info.topics[sp.cmd_topic].msgtype)
        for k, topic in sp.sonars.items():
            sonar_of[topic] = (n, k)
    readings: list[dict[int, tuple[list[int], list[float], list[bool]]]] = [{} for _ in spaces]
    commands: list[tuple[list[int], list[float], list[bool]]] = [([], [], []) for _ in spaces]
    counts = {"commands": 0, "pairs": 0, "clipped": 0, "undecodable_sonar_messages": 0,
              **dict.fromkeys(SKIP_REASONS, 0)}
    stores = {name: decoder.store_for(t) for name, t in info.topics.items()}
    for msg in msgs:
        if msg.topic in sonar_of:
            n, k = sonar_of[msg.topic]
            t_list, v_list, ok_list = readings[n].setdefault(k, ([], [], []))
            try:
                value = float(stores[msg.topic].deserialize_cdr(msg.data, RANGE_TYPE).range)
                ok = True
            except Exception:  # noqa: BLE001 - any decoding failure means "unusable"
                value, ok = math.nan, False
                counts["undecodable_sonar_messages"] += 1
            t_list.append(msg.log_time_ns)
            v_list.append(value)
            ok_list.append(ok)
        elif msg.topic in cmd_of:
            n, msgtype = cmd_of[msg.topic]
            counts["commands"] += 1
            try:
                twist = stores[msg.topic].deserialize_cdr(msg.data, msgtype)
                if msgtype == TWIST_STAMPED_TYPE:
                    twist = twist.twist
                z, x = float(twist.angular.z), float(twist.linear.x)
            except Exception:  # noqa: BLE001 - any decoding failure means "unusable"
                counts["undecodable"] += 1
                continue
            commands[n][0].append(msg.log_time_ns)
            commands[n][1].append(z)
            commands[n][2].append(x == 0.0 and z == 0.0)

    ds, ys, ts = [], [], []
    for n in range(len(spaces)):
        sonars = {k: SonarReadings(np.asarray(t, dtype=np.int64), np.asarray(v, dtype=np.float64),
                                   np.asarray(ok, dtype=bool))
                  for k, (t, v, ok) in readings[n].items()}
        cmds = Commands(np.asarray(commands[n][0], dtype=np.int64),
                        np.asarray(commands[n][1], dtype=np.float64),
                        np.asarray(commands[n][2], dtype=bool))
        result = pair_commands(sonars, cmds, time_step)
        for reason, count in result.skipped.items():
            counts[reason] += count
        counts["clipped"] += result.clipped
        ds.append(result.d)
        ys.append(result.y2d)
        ts.append(result.times)
    counts["pairs"] = int(sum(len(y) for y in ys))
    return (
        np.concatenate(ds) if ds else np.empty((0, GROUP_COUNT)),
        np.concatenate(ys) if ys else np.empty(0),
        np.concatenate(ts) if ts else np.empty(0, dtype=np.int64),
        counts,
    )


__all__ = ["CMD_TYPES", "FRONT_SONARS", "MAX_AGE_STEPS", "SKIP_REASONS", "PairSet", "read_pairs"]
