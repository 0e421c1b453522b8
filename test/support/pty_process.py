"""A process on a pseudo-terminal it has as controlling terminal: keys typed in, the screen
drained continuously (so it never blocks on a full pty) and read back as text."""

from __future__ import annotations

import contextlib
import fcntl
import os
import pty
import signal
import subprocess
import termios
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path


class PtyProcess:
    """A process whose stdin/stdout are a pty it has as controlling terminal (so Ctrl-C
    typed on it raises SIGINT); its output is drained continuously so it never blocks."""

    def __init__(self, argv: Sequence[str], stderr_path: Path, rows: int = 24,
                 cols: int = 80) -> None:
        self.master, self.slave = pty.openpty()
        fcntl.ioctl(self.slave, termios.TIOCSWINSZ,
                    rows.to_bytes(2, "little") + cols.to_bytes(2, "little") + b"\0" * 4)
        self.saved = termios.tcgetattr(self.slave)
        self._err = stderr_path.open("wb")
        slave = self.slave

        def controlling_tty() -> None:  # runs in the child after setsid()
            fcntl.ioctl(0, termios.TIOCSCTTY, 0)

        self.popen = subprocess.Popen(
            list(argv), stdin=slave, stdout=slave, stderr=self._err,
            start_new_session=True, preexec_fn=controlling_tty, close_fds=True,
        )
        self.output = bytearray()
        self._lock = threading.Lock()
        self._stop = False
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        import select

        while not self._stop:
            ready, _, _ = select.select([self.master], [], [], 0.05)
            if ready:
                try:
                    data = os.read(self.master, 65536)
                except OSError:
                    return
                with self._lock:
                    self.output += data

    def text(self) -> str:
        with self._lock:
            return self.output.decode("utf-8", "replace")

    def type(self, keys: bytes) -> None:
        os.write(self.master, keys)

    def close(self) -> None:
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.popen.pid, signal.SIGINT)
            try:
                self.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(timeout=10)
        self._stop = True
        self._thread.join(timeout=2)
        self._err.close()
        os.close(self.master)
        os.close(self.slave)


@contextlib.contextmanager
def pty_process(argv: Sequence[str], stderr_path: Path) -> Iterator[PtyProcess]:
    proc = PtyProcess(argv, stderr_path)
    try:
        yield proc
    finally:
        proc.close()
