"""Strings out of a bag, made safe to print: a topic name is data, not terminal commands.

A bag's topic names, types, profile, library and metadata are whatever its writer put
there; printed raw, an escape sequence in one of them clears the screen or rewrites what
the user reads.  :func:`shown_text` escapes every control character (C0, DEL, C1) and the
Unicode format characters that reorder or hide text, the way Python's ``repr`` would
(``\\x1b``, ``\\n``, ``\\u202e``); everything else is left as it is.
"""

from __future__ import annotations

import re
import shlex
from typing import Any

_UNSAFE = re.compile("[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2060-\u2069\ufeff]")


def _escape(match: re.Match[str]) -> str:
    return match.group().encode("unicode_escape").decode("ascii")


def shown_text(value: Any) -> str:
    """``value`` as text with control and format characters escaped (see the module)."""
    text = value if isinstance(value, str) else str(value)
    return _UNSAFE.sub(_escape, text)


def shell_quote(value: Any) -> str:
    """``value`` quoted for a shell command line the user may copy, escaped first."""
    return shlex.quote(shown_text(value))


__all__ = ["shell_quote", "shown_text"]
