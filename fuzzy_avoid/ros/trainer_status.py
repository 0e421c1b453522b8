"""The ``trainer``'s ``/diagnostics``: what it learns, how well, and what its sonars say.

Three ``diagnostic_msgs/DiagnosticStatus`` named after the node, once a second:

* ``NODE: learning`` -- the phase (reinforcement learning, live demonstrations, paused,
  finished) with its figures: reinforcement steps of ``rl_steps``, complete scans met,
  collisions, failures (steps that ended a trial, by cause) and guard interventions, each
  also per 1000 decisions over the last 1000, the decisions the guard drove while the
  robot recovered (no learning steps), the rule coverage of what was learned from,
  live commands and pairs (and why commands gave none), the bag being recorded;
* ``NODE: sonars`` -- OK "fresh", WARN "no reading yet", ERROR "stale: s03, s07" (the
  oldest reading's age, ``sensor_timeout``, the watchdog's zero commands), as the
  avoidance node's;
* ``NODE: guard`` -- target robot: the guard's parameters and how many commands each of
  its rules decided; target sim: "off".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from fuzzy_avoid.core.constants import RULE_COUNT


def _kv(values: Mapping[str, Any]) -> list[KeyValue]:
    return [KeyValue(key=k, value=str(v)) for k, v in values.items()]


def _learning(name: str, f: Mapping[str, Any]) -> DiagnosticStatus:
    live = f["phase"] == "live"
    if f.get("finished"):
        level, message = DiagnosticStatus.OK, "finished"
    elif f.get("paused"):
        level, message = DiagnosticStatus.WARN, (
            "paused (live demonstrations)" if live else "paused (reinforcement learning)")
    elif live:
        level, message = DiagnosticStatus.OK, (
            f"live demonstrations: {f['pairs']} pairs from {f['commands']} commands")
    elif f.get("stale"):
        level, message = DiagnosticStatus.ERROR, "reinforcement learning held: stale sonars"
    else:
        level, message = DiagnosticStatus.OK, (
            f"reinforcement learning: step {f['steps']} of {f['rl_steps']}")
    causes = f.get("causes", {})
    values: dict[str, Any] = {
        "phase": "live demonstrations" if live else "reinforcement learning",
        "target": f["target"],
        "paused": str(bool(f.get("paused"))).lower(),
        "steps": f["steps"],
        "rl_steps": f["rl_steps"],
        "scans received": f["scans"],
        "collisions": f["collisions"],
        "failures": f["failures"],
        "failures per 1000 steps": f"{f['failures_per_1000']:.1f}",
        **{f"failures: {cause}": n for cause, n in causes.items()},
        "guard interventions": f["interventions"],
        "guard interventions per 1000 steps": f"{f['interventions_per_1000']:.1f}",
        "recovery decisions": f.get("recovery", 0),
        "rule coverage": f"{f['coverage']}/{RULE_COUNT}",
        "live commands": f["commands"],
        "live pairs": f["pairs"],
        **{f"live skipped: {k}": v for k, v in f.get("skipped", {}).items() if v},
        "recording": f.get("recording") or "no",
        "learning steps per second": f"{f['rate']:.2f}",
    }
    return DiagnosticStatus(level=level, name=f"{name}: learning", hardware_id=name,
                            message=message, values=_kv(values))


def _sonars(name: str, f: Mapping[str, Any]) -> DiagnosticStatus:
    status = DiagnosticStatus(name=f"{name}: sonars", hardware_id=name)
    stale = f.get("stale")
    if not f.get("heard"):
        status.level, status.message = DiagnosticStatus.WARN, "no reading yet"
    elif stale:
        status.level = DiagnosticStatus.ERROR
        status.message = "stale: " + ", ".join(f"s{k:02d}" for k in stale)
    else:
        status.level, status.message = DiagnosticStatus.OK, "fresh"
    oldest = float(f.get("oldest", math.inf))
    status.values = _kv({
        "oldest reading age (s)": f"{oldest:.3f}" if math.isfinite(oldest) else "never",
        "sensor_timeout (s)": f"{f['sensor_timeout']:g}",
        "watchdog stops": f.get("watchdog_stops", 0)})
    return status


def _guard(name: str, f: Mapping[str, Any]) -> DiagnosticStatus:
    on = f["target"] == "robot"
    return DiagnosticStatus(
        level=DiagnosticStatus.OK, name=f"{name}: guard", hardware_id=name,
        message="on: every exploratory command" if on else "off (target sim)",
        values=_kv({"guard": f.get("guard", "off"),
                    "guard interventions": f["interventions"],
                    **{f"rule {rule}": n for rule, n in sorted(f.get("rules", {}).items())}}))


def diagnostics(name: str, figures: Mapping[str, Any]) -> DiagnosticArray:
    """The /diagnostics message of trainer ``name`` for its ``figures`` (the node's)."""
    return DiagnosticArray(status=[_learning(name, figures), _sonars(name, figures),
                                   _guard(name, figures)])


__all__ = ["diagnostics"]
