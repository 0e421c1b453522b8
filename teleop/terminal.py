"""The operator's terminal: key input without Enter or echo, and full-screen drawing.

:class:`Terminal` switches the tty to "cbreak" mode (no line buffering, no echo, but
Ctrl-C still raises SIGINT, which :func:`fuzzy_avoid.ros.node_support.run` turns into a clean
stop), switches to the alternate screen and hides the cursor.  :meth:`Terminal.restore`
undoes all of it; it is idempotent, called by the node's ``close()`` on every exit path and
registered with :mod:`atexit` as a last resort.  (After a SIGKILL nothing can run: type
``reset`` to repair the terminal.)

Plain ANSI escape codes only; no curses needed.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import select
import sys
import termios
from typing import Any, TextIO

from fuzzy_avoid.errors import TerminalError

ENTER_SCREEN = "\x1b[?1049h\x1b[?25l\x1b[2J"  # alternate screen, hide cursor, clear
LEAVE_SCREEN = "\x1b[?25h\x1b[?1049l"  # show cursor, main screen


class Terminal:
    """A tty in cbreak mode with non-blocking reads; ``restore()`` puts everything back."""

    def __init__(self, fd: int | None = None, out: TextIO | None = None,
                 full_screen: bool = True) -> None:
        self.fd = sys.stdin.fileno() if fd is None else fd
        self.out = out if out is not None else sys.stdout
        self.full_screen = full_screen
        self._saved: list[Any] | None = None
        self._screen_on = False

    @staticmethod
    def available(fd: int | None = None) -> bool:
        """True when ``fd`` (default stdin) is a terminal."""
        try:
            return os.isatty(sys.stdin.fileno() if fd is None else fd)
        except (OSError, ValueError):
            return False

    def enter(self) -> None:
        """Switch to cbreak mode (and the alternate screen); TerminalError if no tty."""
        if not os.isatty(self.fd):
            raise TerminalError("stdin is not a terminal")
        self._saved = termios.tcgetattr(self.fd)
        mode = termios.tcgetattr(self.fd)
        mode[3] &= ~(termios.ICANON | termios.ECHO)  # lflag: keep ISIG for Ctrl-C
        mode[6][termios.VMIN] = 0
        mode[6][termios.VTIME] = 0
        termios.tcsetattr(self.fd, termios.TCSADRAIN, mode)
        atexit.register(self.restore)
        if self.full_screen and self._out_is_tty():
            self.out.write(ENTER_SCREEN)
            self.out.flush()
            self._screen_on = True

    def read(self) -> bytes:
        """Whatever bytes are waiting on the terminal (b'' when none); never blocks."""
        try:
            ready, _, _ = select.select([self.fd], [], [], 0)
            if not ready:
                return b""
            return os.read(self.fd, 1024)
        except (OSError, ValueError):
            return b""

    def draw(self, lines: list[str]) -> None:
        """Redraw the whole screen from the top-left corner."""
        text = "\x1b[H" + "".join(f"{line}\x1b[K\r\n" for line in lines[:-1])
        text += (lines[-1] if lines else "") + "\x1b[K\x1b[J"
        with contextlib.suppress(OSError, ValueError):
            self.out.write(text)
            self.out.flush()

    def restore(self) -> None:
        """Give the terminal back as it was; safe to call more than once."""
        if self._screen_on:
            self._screen_on = False
            with contextlib.suppress(OSError, ValueError):
                self.out.write(LEAVE_SCREEN)
                self.out.flush()
        saved, self._saved = self._saved, None
        if saved is not None:
            with contextlib.suppress(termios.error, OSError, ValueError):
                termios.tcsetattr(self.fd, termios.TCSADRAIN, saved)
        with contextlib.suppress(Exception):
            atexit.unregister(self.restore)

    def _out_is_tty(self) -> bool:
        try:
            return self.out.isatty()
        except (AttributeError, ValueError):
            return False
