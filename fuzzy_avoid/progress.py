"""A small progress line for long commands (training, experiments, the demo).

On a terminal it redraws one line in place; otherwise (CI logs, pipes) it prints a line at
most every ``interval`` seconds, so logs stay short but show that work goes on.
Always writes to stderr, leaving stdout for results (``--json``).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """``Progress(total, "label")``; ``update(done, ESE=..., ...)``; ``close()``."""

    def __init__(self, total: int | None, label: str, *, stream: TextIO | None = None,
                 interval: float = 2.0, enabled: bool = True) -> None:
        self.total = total
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.monotonic()
        self._last = 0.0
        self._line = ""

    def update(self, done: int, force: bool = False, **fields: object) -> None:
        """Report ``done`` units of work and any named figures (formatted compactly)."""
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < (0.1 if self.tty else self.interval):
            return
        self._last = now
        self._line = self._format(done, now, fields)
        if self.tty:
            self.stream.write("\r" + self._line[:200] + "\x1b[K")
        else:
            self.stream.write(self._line + "\n")
        self.stream.flush()

    def _format(self, done: int, now: float, fields: dict[str, object]) -> str:
        elapsed = now - self.start
        if self.total:
            frac = min(1.0, done / self.total)
            bar = "#" * int(20 * frac) + "-" * (20 - int(20 * frac))
            head = f"{self.label} [{bar}] {done}/{self.total}"
            if 0 < frac < 1:
                head += f" eta {elapsed * (1 - frac) / frac:.0f}s"
        else:
            head = f"{self.label} {done}"
        parts = [head, f"{elapsed:.0f}s"]
        for key, value in fields.items():
            parts.append(f"{key} {value:.4g}" if isinstance(value, float) else f"{key} {value}")
        return "  ".join(parts)

    def close(self, done: int | None = None, **fields: object) -> None:
        """Final line (always printed when enabled)."""
        if not self.enabled:
            return
        if done is not None or fields:
            self.update(done if done is not None else 0, force=True, **fields)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
