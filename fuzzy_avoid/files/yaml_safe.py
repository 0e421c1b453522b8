"""YAML for the files users write by hand (worlds, bag metadata): safe, strict, small.

PyYAML's ``safe_load`` is safe from code execution but not from surprises:

* it reads YAML 1.1, where ``1e300`` (no dot in the mantissa) is a *string*; here every
  float of the YAML 1.2 core schema (``1e300``, ``-2E-3``, ``.5``) is a float;
* a mapping with the same key twice silently keeps the last value; here it is an error
  naming the key and its line;
* aliases can expand a few hundred bytes into gigabytes (a "billion laughs" bomb); here a
  document may use at most :data:`MAX_ALIASES` aliases, and :func:`quote` keeps whatever an
  error message shows of a value short, without building its full text first.
"""

from __future__ import annotations

import re
from reprlib import Repr
from typing import Any

import yaml

from fuzzy_avoid.errors import InputError

#: Aliases (``*name``) a document may use; a world file needs none, a bag's metadata few.
MAX_ALIASES = 16
#: Characters of a value an error message quotes.
QUOTE_CHARS = 80

_FLOAT_12 = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")


class YamlError(InputError):
    """A YAML text that is not valid, or not acceptable; names the problem and the line."""


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats, no duplicate keys, and a cap on aliases."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise YamlError(f"more than {MAX_ALIASES} YAML aliases (at line "
                                f"{mark.line + 1}): refused (an alias bomb?)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class says so
                break
            if first is not None:
                raise YamlError(f"duplicate key {quote(key)} at line "
                                f"{key_node.start_mark.line + 1} (first at line {first})")
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 core-schema numbers (the 1.1 resolver reads "1e300" as a string) are tried
# first; the resolvers of the safe loader stay for everything else (.inf, 0x1F, dates).
_StrictLoader.yaml_implicit_resolvers = {
    first: ([("tag:yaml.org,2002:float", _FLOAT_12)] if first in "-+0123456789." else [])
    + list(resolvers)
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


def _int_or_float(loader: _StrictLoader, node: Any) -> Any:
    text = loader.construct_scalar(node)
    if re.fullmatch(r"[-+]?[0-9]+", text):
        return int(text)
    if _FLOAT_12.match(text):
        return float(text)
    return yaml.SafeLoader.construct_yaml_float(loader, node)  # .inf, .nan, 1_0.5, ...


_StrictLoader.add_constructor("tag:yaml.org,2002:float", _int_or_float)


def load_yaml(text: str) -> Any:
    """Parse ``text`` (see the module docstring); :class:`YamlError` on a bad document."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader: no arbitrary objects
    except YamlError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise YamlError(f"invalid YAML{where}: {problem}") from None


_QUOTER = Repr()
_QUOTER.maxlevel = 3
_QUOTER.maxlist = _QUOTER.maxtuple = _QUOTER.maxdict = _QUOTER.maxset = 6
_QUOTER.maxstring = _QUOTER.maxother = QUOTE_CHARS


def quote(value: Any) -> str:
    """``repr(value)`` cut to a few dozen characters, built without expanding it whole."""
    text = _QUOTER.repr(value)
    return text if len(text) <= QUOTE_CHARS + 10 else text[:QUOTE_CHARS] + "..."


__all__ = ["MAX_ALIASES", "YamlError", "load_yaml", "quote"]
