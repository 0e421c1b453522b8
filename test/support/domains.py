"""Which ROS_DOMAIN_IDs the suite's ROS tests may take (no test functions here).

On a shared machine the suite must stay on the domains its user allows, not count up from 1
into other people's:

* ``FUZZY_AVOID_TEST_DOMAINS=LO-HI`` (or one number): the tests take free domains from that
  range, one per test, coordinated with other runs on this machine (``domain_coordinator``'s
  lock ports), and fail with a clear message when all of them are held;
* else an exported ``ROS_DOMAIN_ID``: every test runs on that domain (one test after
  another), which is held for the test like any other;
* else free domains from 1 up, as ``domain_coordinator`` picks them.

The environment is read when the suite starts (the fixtures export each test's domain while
it runs, so a later test must not take that for the user's choice).
"""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Iterator

#: The largest ROS_DOMAIN_ID (rmw's limit with the default port layout).
MAX_DOMAIN_ID = 232
#: The range variable.
RANGE_VAR = "FUZZY_AVOID_TEST_DOMAINS"
#: domain_coordinator's lock ports: PORT_BASE + domain id, held while the domain is in use.
PORT_BASE = 32768


class DomainChoiceError(ValueError):
    """The user's choice of domains is malformed, or every allowed domain is taken."""


def parse_range(text: str) -> range:
    """``"LO-HI"`` or ``"N"`` as the domain ids it allows (both ends included)."""
    parts = text.strip().split("-")
    try:
        if len(parts) == 1:
            lo = hi = int(parts[0])
        elif len(parts) == 2:
            lo, hi = int(parts[0]), int(parts[1])
        else:
            raise ValueError(text)
    except ValueError:
        raise DomainChoiceError(f"{RANGE_VAR}={text!r}: expected LO-HI or one domain id, "
                                "e.g. 40-49") from None
    if not 0 <= lo <= hi <= MAX_DOMAIN_ID:
        raise DomainChoiceError(f"{RANGE_VAR}={text!r}: need 0 <= LO <= HI <= {MAX_DOMAIN_ID}")
    return range(lo, hi + 1)


def allowed_domains(environ: dict[str, str] | os._Environ[str]) -> tuple[range, str]:
    """The domains the tests may take, and where that choice came from (for messages)."""
    given = environ.get(RANGE_VAR, "").strip()
    if given:
        return parse_range(given), f"{RANGE_VAR}={given}"
    exported = environ.get("ROS_DOMAIN_ID", "").strip()
    if exported:
        if not exported.isdigit() or int(exported) > MAX_DOMAIN_ID:
            raise DomainChoiceError(f"ROS_DOMAIN_ID={exported!r} is not a domain id "
                                    f"(0..{MAX_DOMAIN_ID})")
        return range(int(exported), int(exported) + 1), f"ROS_DOMAIN_ID={exported}"
    return range(1, 101), "free domains from 1 (set ROS_DOMAIN_ID or " + RANGE_VAR + ")"


#: Read once, when the suite starts.
ALLOWED, SOURCE = allowed_domains(os.environ)


@contextlib.contextmanager
def hold_domain(domains: range = ALLOWED, source: str = SOURCE) -> Iterator[int]:
    """A domain id from ``domains`` that no other coordinated run holds, held meanwhile.

    The hold is domain_coordinator's (a bound port per domain), so demos, benchmarks and
    other suites on this machine that pick their domains with it keep out of ours.
    """
    for dom in domains:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            sock.bind(("127.0.0.1", PORT_BASE + dom))
        except OSError:
            sock.close()
            continue
        try:
            yield dom
        finally:
            sock.close()
        return
    raise DomainChoiceError(f"no free ROS domain for the test: {source} allows "
                            f"{domains.start}..{domains.stop - 1}, and every one is held by "
                            "another run on this machine")


__all__ = ["ALLOWED", "SOURCE", "DomainChoiceError", "allowed_domains", "hold_domain",
           "parse_range"]
