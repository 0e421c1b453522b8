"""What an executable's parameters are: names, types, defaults, ranges, help (ROS-free).

Every executable of the package describes itself with a :class:`NodeSpec`; ``--help``
prints it (:func:`help_text`), start-up checks each value against it (:func:`coerce`), and
the shipped parameter files and launch files are checked against the same specs.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fuzzy_avoid.errors import ParameterError


@dataclass(frozen=True)
class Param:
    """One ROS parameter: name, default (its type is the parameter's type), description.

    Numbers have a range ``[low, high]`` (either end may be None: open), shown by ``--help``
    and enforced at start-up; a double must also be finite.  ``check`` returns an error text
    for a bad value (or None); ``choices`` restricts strings.  A default of ``[]`` means a
    list of strings.  ``read_only`` parameters are read at start-up only: a later
    ``ros2 param set`` is refused with that reason.
    """

    name: str
    default: bool | int | float | str | list[str]
    description: str
    check: Callable[[Any], str | None] | None = None
    choices: tuple[str, ...] = ()
    low: float | None = None
    high: float | None = None
    read_only: bool = True

    def range_text(self) -> str:
        """The range in words, e.g. ``[0.05, 2]`` or ``>= 0``; '' when unbounded."""
        if self.low is not None and self.high is not None:
            return f"[{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f">= {self.low:g}"
        if self.high is not None:
            return f"<= {self.high:g}"
        return ""


@dataclass(frozen=True)
class NodeSpec:
    """The user-facing description of an executable: what `--help` prints."""

    executable: str
    node_name: str
    summary: str
    description: str = ""
    params: tuple[Param, ...] = ()
    interfaces: tuple[str, ...] = field(default=())  # lines like "pub  cmd_vel  Twist"

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)


def help_text(spec: NodeSpec) -> str:
    """The `--help` page: purpose, usage, interfaces and parameters with defaults."""
    lines = [f"{spec.executable} -- {spec.summary}", ""]
    lines.append(
        f"usage: ros2 run fuzzy_avoid {spec.executable} [--ros-args -p NAME:=VALUE ...]"
    )
    if spec.description:
        lines += ["", *textwrap.wrap(textwrap.dedent(spec.description).strip(), 88)]
    if spec.interfaces:
        lines += ["", "interfaces:", *(f"  {line}" for line in spec.interfaces)]
    if spec.params:
        lines += ["", "parameters (default):"]
        for p in spec.params:
            default = _format_value(p.default)
            kind = _type_name(p.default)
            lines.append(f"  {p.name} ({kind}, default {default})")
            text = p.description + (f" One of: {', '.join(p.choices)}." if p.choices else "")
            if p.range_text():
                text += f" Range {p.range_text()}."
            if not p.read_only:
                text += " Can be changed while the node runs."
            lines += [f"      {t}" for t in textwrap.wrap(text, 80)]
    return "\n".join(lines) + "\n"


def _type_name(value: object) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    if isinstance(value, list):
        return "string list"
    return "string"


def _format_value(value: object) -> str:
    if isinstance(value, str):
        return repr(value) if value else "''"
    if isinstance(value, list):
        return "[" + ", ".join(value) + "]"
    return str(value).lower() if isinstance(value, bool) else str(value)


def coerce(param: Param, value: Any) -> Any:
    """Check ``value`` against ``param``'s type (int is accepted for a double)."""
    default = param.default
    name = param.name
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(f"parameter '{name}' must be true or false, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"parameter '{name}' must be an integer, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"parameter '{name}' must be a number, got {value!r}")
        value = float(value)
    elif isinstance(default, list):
        if isinstance(value, str):
            value = [value] if value else []
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ParameterError(f"parameter '{name}' must be a list of strings, got {value!r}")
        value = list(value)
    elif not isinstance(value, str):
        raise ParameterError(f"parameter '{name}' must be a string, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' must be a finite number, got {value!r}")
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if numeric and ((param.low is not None and value < param.low)
                    or (param.high is not None and value > param.high)):
        raise ParameterError(f"parameter '{name}' must be in {param.range_text()}, "
                             f"got {value!r}")
    if param.choices and value not in param.choices:
        raise ParameterError(
            f"parameter '{name}' must be one of {', '.join(param.choices)}, got {value!r}"
        )
    if param.check is not None:
        problem = param.check(value)
        if problem:
            raise ParameterError(f"parameter '{name}' {problem} (got {value!r})")
    return value
