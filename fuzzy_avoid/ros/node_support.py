"""What every executable of the package shares: parameters, `--help`, start-up and shutdown.

``ros2 run fuzzy_avoid EXE --ros-args -p name:=value`` reaches ``run(spec, factory)``:

* ``-h``/``--help`` (before ``--ros-args``) prints the node's purpose, topics and parameters
  and exits 0 without starting ROS;
* any other argument before ``--ros-args`` is a usage error (exit 2);
* parameters are declared with dynamic typing and then checked here, so a wrong type or
  value gives one clear line naming the parameter and exit code 1 -- not a traceback;
* SIGINT and SIGTERM stop the spin loop while the context is still valid, so the node's
  ``close()`` can still publish (a zero Twist) and flush files before ROS shuts down.

rclpy is imported only inside :func:`run` and :func:`declare_parameters`, so `--help` and
the ROS-free parts of the package never load it.
"""

from __future__ import annotations

import difflib
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from types import FrameType
from typing import TYPE_CHECKING, Any, Protocol

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import (
    ExternalShutdownException,
    SingleThreadedExecutor,
)
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from fuzzy_avoid.errors import FuzzyAvoidError, ParameterError, one_line
from fuzzy_avoid.ros.params import NodeSpec, coerce, help_text

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.node import Node


def declare_parameters(node: Node, spec: NodeSpec) -> dict[str, Any]:
    """Declare ``spec``'s parameters on ``node`` and return their checked values."""

    values: dict[str, Any] = {}
    for p in spec.params:
        try:
            if isinstance(p.default, list) and not p.default:
                # rclpy refuses dynamic typing together with an explicit type, and cannot
                # infer a type from []: declare it as a string list.
                descriptor = ParameterDescriptor(description=p.description,
                                                 read_only=p.read_only)
                node.declare_parameter(p.name, Parameter.Type.STRING_ARRAY, descriptor)
                raw = node.get_parameter_or(p.name, Parameter(p.name, value=[])).value
                raw = [] if raw is None else raw
            else:
                descriptor = ParameterDescriptor(description=p.description, dynamic_typing=True,
                                                 read_only=p.read_only)
                raw = node.declare_parameter(p.name, p.default, descriptor).value
        except ParameterError:
            raise
        except Exception as exc:  # rclpy's type errors, made one clear line
            raise ParameterError(f"parameter '{p.name}': {exc}") from exc
        values[p.name] = coerce(p, raw)
    warn_unknown_parameters(node, spec)
    return values


#: Parameters every rclpy node has, besides a spec's own.
_BUILT_IN_PARAMETERS = ("use_sim_time", "start_type_description_service")


def warn_unknown_parameters(node: Node, spec: NodeSpec) -> list[str]:
    """Warn once per ``-p NAME:=...`` (or params-file entry) that names no parameter of the
    node -- a misspelling would otherwise be ignored in silence; returns the names."""
    overrides = getattr(node, "_parameter_overrides", {}) or {}
    known = {p.name for p in spec.params} | set(_BUILT_IN_PARAMETERS)
    unknown = sorted(n for n in overrides if n not in known and not n.startswith("qos_overrides."))
    for name in unknown:
        close = difflib.get_close_matches(name, sorted(known), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        node.get_logger().warning(f"unknown parameter '{name}'{hint}: ignored; "
                                  f"`{spec.executable} --help` lists the parameters")
    return unknown


#: Seconds between two repeats of a "still waiting" or throttled warning.
WARN_PERIOD = 5.0


def topic_span(topics: Sequence[str]) -> str:
    """A run of sibling topics as one name: ``/sonar/s01..s24`` (or the single name)."""
    if len(topics) < 2:
        return "".join(topics)
    return f"{topics[0]}..{topics[-1].rsplit('/', 1)[-1]}"


def waiting_for(node: Node, topics: Sequence[str]) -> str:
    """What a node waiting for readings on ``topics`` should say: which topics, and whether
    anything publishes them yet (a missing driver and a silent one need different fixes)."""
    publishers = sum(1 for t in topics if node.count_publishers(t) > 0)
    what = ("no publisher yet" if publishers == 0 else
            f"{publishers} of {len(topics)} have a publisher, no reading yet")
    return f"waiting for {topic_span(topics)} ({what})"


class ManagedNode(Protocol):
    """What :func:`run` needs of a node object built by the factory."""

    node: Node

    def close(self) -> None:
        """Stop actuators, flush files; called with the context still valid."""

    def done(self) -> bool:
        """True when the node has finished its job and wants to exit."""


#: How long shutdown waits for reliable subscribers to acknowledge the last messages (s).
FINAL_DELIVERY_TIMEOUT = 2.0


def _deliver_last_messages(node: Node, timeout: float) -> None:
    """Wait, at most ``timeout`` s in all, until reliable subscribers have every message.

    A node's last words are usually a zero Twist from ``close()``; destroying the node at
    once can drop it on the wire, and a robot that never hears it keeps driving.
    """

    end = time.monotonic() + timeout
    for pub in list(node.publishers):
        left = end - time.monotonic()
        if left <= 0:
            return
        try:
            pub.wait_for_all_acked(Duration(seconds=left))
        except Exception:  # noqa: BLE001 -- shutting down: never fail here
            return


def _split_argv(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    args = list(argv)
    if "--ros-args" in args:
        i = args.index("--ros-args")
        return args[:i], args[i:]
    return args, []


def run(
    spec: NodeSpec,
    factory: Callable[[Context], ManagedNode],
    argv: Sequence[str] | None = None,
) -> int:
    """Start, spin and stop one node; returns the exit code (see module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    own, ros_args = _split_argv(argv)
    if any(a in ("-h", "--help") for a in own):
        sys.stdout.write(help_text(spec))
        return 0
    if own:
        sys.stderr.write(
            f"usage: ros2 run fuzzy_avoid {spec.executable} [--ros-args ...]\n"
            f"{spec.executable}: error: unrecognized arguments: {' '.join(own)} "
            f"(try --help)\n"
        )
        return 2

    context = rclpy.Context()
    try:
        rclpy.init(
            args=[spec.executable, *ros_args],
            context=context,
            signal_handler_options=SignalHandlerOptions.NO,
        )
    except Exception as exc:  # noqa: BLE001 -- rcl rejects malformed --ros-args here
        sys.stderr.write(f"{spec.executable}: error: bad ROS arguments: {exc}\n")
        return 2

    stop = {"signal": 0}

    def _on_signal(signum: int, _frame: FrameType | None) -> None:
        stop["signal"] = signum

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    managed: ManagedNode | None = None
    code = 0
    try:
        managed = factory(context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(managed.node)
        while not stop["signal"] and not managed.done() and context.ok():
            executor.spin_once(timeout_sec=0.05)
    except (FuzzyAvoidError, OSError) as exc:  # bad input or environment: one line
        if os.environ.get("FUZZY_AVOID_DEBUG"):
            raise
        sys.stderr.write(f"{spec.executable}: error: {one_line(exc)}\n")
        code = 1
    except ExternalShutdownException:
        pass
    except Exception:  # noqa: BLE001 -- a bug: its traceback, after the robot is stopped
        sys.stderr.write(f"{spec.executable}: internal error (a bug), traceback follows\n")
        traceback.print_exc()
        code = 1
    finally:
        if managed is not None:
            try:
                managed.close()
            except Exception as exc:  # noqa: BLE001 -- report, keep shutting down
                sys.stderr.write(f"{spec.executable}: error while closing: {exc}\n")
                code = code or 1
            if context.ok():
                _deliver_last_messages(managed.node, FINAL_DELIVERY_TIMEOUT)
            managed.node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        for s, handler in previous.items():
            signal.signal(s, handler)
    if code == 0 and managed is not None and hasattr(managed, "exit_code"):
        code = int(managed.exit_code)
    return code
