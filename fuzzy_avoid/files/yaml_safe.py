"""YAML for the files users write by hand (worlds, bag metadata): safe, strict, small.

PyYAML's ``safe_load`` is safe from code execution but not from surprises:

* it reads YAML 1.1, where ``1e300`` (no dot in the mantissa) is a *string*; here every
  float of the YAML 1.2 core schema (``1e300``, ``-2E-3``, ``.5``) is a float;
* a mapping with the same key twice silently keeps the last value; here it is an error
  naming the key and its line;
* aliases can expand a few hundred bytes into gigabytes (a "billion laughs" bomb); here a
  document may use at most :data:`MAX_ALIASES` aliases, and :func:`quote` keeps whatever an
  error message shows of a value short, without building its full text first;
* an integer of thousands of digits ends in Python's digit-limit ``ValueError`` (or later in
  an ``OverflowError`` wherever it is used as a float); here an integer beyond the range of
  a float is a :class:`YamlError` naming its field and line, since no field of these files
  can hold it;
* its composer recurses once per level of nesting, so ``[[[[...`` a few thousand deep ends
  in a ``RecursionError``; here a document may nest at most :data:`MAX_DEPTH` levels;
* it parses in pure Python, a few hundred kilobytes a second; here a text (or a file, read
  with :func:`read_yaml_file`, which checks the size before reading) may hold at most
  :data:`MAX_YAML_BYTES`, so every refusal comes at once and every accepted file parses in
  bounded time.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Callable
from reprlib import Repr
from typing import Any

import yaml

from fuzzy_avoid.errors import InputError

#: Aliases (``*name``) a document may use; a world file needs none, a bag's metadata few.
MAX_ALIASES = 16
#: Characters of a value an error message quotes.
QUOTE_CHARS = 80
#: Deepest nesting of sequences and mappings a document may have (a world needs 4, a
#: bag's metadata.yaml 8).
MAX_DEPTH = 32
#: Largest YAML text or file read, bytes (a bag's metadata.yaml with a few hundred topics,
#: a world of the largest size :mod:`sim_node.world` accepts, fit well within it).
MAX_YAML_BYTES = 256 * 1024

_FLOAT_12 = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")


class YamlError(InputError):
    """A YAML text that is not valid, or not acceptable; names the problem and the line."""


class _BadScalarError(YamlError):
    """A number scalar that cannot be read (beyond the float range, or malformed under an
    explicit ``!!int`` / ``!!float`` tag); :meth:`_StrictLoader.construct_document` names
    its field, since only the document's root knows the path to it."""

    def __init__(self, node: Any, problem: str) -> None:
        super().__init__(problem)
        self.node = node
        self.problem = problem


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats, no duplicate keys, a cap on aliases, and no integers
    beyond the float range."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise YamlError(f"more than {MAX_ALIASES} YAML aliases (at line "
                                f"{mark.line + 1}): refused (an alias bomb?)")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise YamlError(f"nested more than {MAX_DEPTH} levels deep (at line "
                                f"{mark.line + 1}, column {mark.column + 1}): refused "
                                f"(the limit is MAX_DEPTH = {MAX_DEPTH})")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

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

    def construct_document(self, node: Any) -> Any:
        try:
            return super().construct_document(node)
        except _BadScalarError as exc:
            raise YamlError(f"{_path_to(node, exc.node)} (line {exc.node.start_mark.line + 1})"
                            f": {exc.problem}") from None


# YAML 1.2 core-schema numbers (the 1.1 resolver reads "1e300" as a string) are tried
# first; the resolvers of the safe loader stay for everything else (.inf, 0x1F, dates).
_StrictLoader.yaml_implicit_resolvers = {
    first: ([("tag:yaml.org,2002:float", _FLOAT_12)] if first in "-+0123456789." else [])
    + list(resolvers)
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


def _checked_int(node: Any, make: Callable[[], Any]) -> int:
    """``make()`` as an int; :class:`_BadScalarError` when it is beyond the float range (or so
    long that Python's digit limit, far beyond that range, refuses to read it) or is no
    integer at all."""
    try:
        value = int(make())
    except ValueError:
        digits = _digits(node.value)
        if len(digits) > sys.float_info.max_10_exp and digits.isdigit():
            raise _BadScalarError(node, _too_large(digits)) from None
        raise _BadScalarError(node, f"not an integer: {quote(node.value)}") from None
    if abs(value) > sys.float_info.max:
        raise _BadScalarError(node, _too_large(_digits(node.value)))
    return value


def _too_large(digits: str) -> str:
    """The problem, with the count of digits rather than the digits (they may be many)."""
    return f"an integer of {len(digits)} digits, beyond the range of any number"


def _int_or_float(loader: _StrictLoader, node: Any) -> Any:
    """Plain decimal integers as int, every other YAML 1.2 / 1.1 float as float."""
    text = loader.construct_scalar(node)
    if re.fullmatch(r"[-+]?[0-9]+", text):
        return _checked_int(node, lambda: int(text))
    if _FLOAT_12.match(text):
        return float(text)
    try:  # .inf, .nan, 1_0.5, 1:30.5, ...
        return yaml.SafeLoader.construct_yaml_float(loader, node)
    except ValueError:  # only under an explicit !!float tag
        raise _BadScalarError(node, f"not a number: {quote(text)}") from None


def _int(loader: _StrictLoader, node: Any) -> int:
    """The safe loader's integers (0x1F, 0b101, 1_000, !!int 42) within the float range."""
    return _checked_int(node, lambda: yaml.SafeLoader.construct_yaml_int(loader, node))


def _digits(text: str) -> str:
    """The digits of an integer scalar, without sign, base prefix, separators or leading 0s."""
    body = re.sub(r"^[-+]?(?:0[xXbBoO])?", "", text.replace("_", ""))
    return re.sub(r"[^0-9a-fA-F]", "", body).lstrip("0") or "0"


def _path_to(root: Any, target: Any) -> str:
    """Where ``target`` sits below ``root``: ``circles[0].r`` (a key: ``... (key)``)."""
    seen: set[int] = set()
    stack: list[tuple[Any, str]] = [(root, "")]
    while stack:
        node, path = stack.pop()
        if node is target:
            return path or "the document"
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((child, f"{path}[{i}]") for i, child in enumerate(node.value))
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                name = _key_name(key)
                inner = f"{path}.{name}" if path else name
                stack += [(key, f"{inner} (key)"), (value, inner)]
    return "a value"


def _key_name(node: Any) -> str:
    """A mapping key as a field name, cut short (a key may itself be the long value)."""
    text = str(node.value) if isinstance(node, yaml.ScalarNode) else "?"
    return text if len(text) <= 40 else text[:37] + "..."


_StrictLoader.add_constructor("tag:yaml.org,2002:float", _int_or_float)
_StrictLoader.add_constructor("tag:yaml.org,2002:int", _int)


def load_yaml(text: str) -> Any:
    """Parse ``text`` (see the module docstring); :class:`YamlError` on a bad document."""
    if len(text) > MAX_YAML_BYTES:
        raise YamlError(f"{len(text)} characters of YAML, over the limit of {MAX_YAML_BYTES} "
                        "(MAX_YAML_BYTES): refused")
    try:
        return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader: no arbitrary objects
    except YamlError:
        raise
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise YamlError(f"invalid YAML{where}: {problem}") from None


def read_yaml_file(path: str | os.PathLike[str]) -> Any:
    """Read and parse a YAML file of at most :data:`MAX_YAML_BYTES` (checked before reading).

    Raises :class:`YamlError` for a file too large, not UTF-8 or not valid YAML (the
    message names the problem, not the file: callers add the name they show), and
    ``OSError`` when the file cannot be read.
    """
    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        if size > MAX_YAML_BYTES:
            raise YamlError(f"a file of {size} bytes, over the limit of {MAX_YAML_BYTES} "
                            "bytes for YAML (MAX_YAML_BYTES): refused")
        data = fh.read(MAX_YAML_BYTES + 1)
    if len(data) > MAX_YAML_BYTES:  # it grew since fstat
        raise YamlError(f"more than {MAX_YAML_BYTES} bytes of YAML (MAX_YAML_BYTES): refused")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlError(f"not UTF-8 text (byte {exc.start})") from None
    return load_yaml(text)


_QUOTER = Repr()
_QUOTER.maxlevel = 3
_QUOTER.maxlist = _QUOTER.maxtuple = _QUOTER.maxdict = _QUOTER.maxset = 6
_QUOTER.maxstring = _QUOTER.maxother = QUOTE_CHARS


def quote(value: Any) -> str:
    """``repr(value)`` cut to a few dozen characters, built without expanding it whole."""
    text = _QUOTER.repr(value)
    return text if len(text) <= QUOTE_CHARS + 10 else text[:QUOTE_CHARS] + "..."


__all__ = ["MAX_ALIASES", "MAX_DEPTH", "MAX_YAML_BYTES", "YamlError", "load_yaml", "quote",
           "read_yaml_file"]
