"""Keep freed heap memory in the process, so that large numpy temporaries stay cheap.

The batch simulator makes dozens of temporary arrays of a few hundred kB to a few MB per
step.  glibc's malloc gives memory of that size back to the kernel when it is freed
(``munmap``, or trimming the top of the heap), so the next step touches fresh pages
and pays a page fault for every 4 kB, a large share of a batch step's cost (docs/design.md,
"The simulator").  Raising the mmap and trim thresholds keeps the freed memory for reuse.  The
price is that the process keeps up to its peak heap size.

This is a process-wide setting; :func:`keep_freed_memory` applies it once (glibc only,
a no-op elsewhere) and :class:`sim_node.sim.BatchSimulator` calls it.  Set
``FUZZY_AVOID_NO_MALLOPT=1`` to leave the allocator alone.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_MMAP_THRESHOLD = 32 * 1024 * 1024  # glibc's maximum on 64-bit
_TRIM_THRESHOLD = 256 * 1024 * 1024

_done = False


def keep_freed_memory() -> bool:
    """Apply the malloc settings once per process; True if they are in effect."""
    global _done
    if _done:
        return True
    if os.environ.get("FUZZY_AVOID_NO_MALLOPT"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    ok = bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD))
    _done = ok
    return ok
