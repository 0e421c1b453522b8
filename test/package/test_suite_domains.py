"""The suite keeps to the ROS domains its user allows (support/domains.py)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest
from support import domains

from conftest import REPO

#: Set by the runs below: the domain the inner test must be given.
EXPECT = "FUZZY_AVOID_TEST_EXPECT_DOMAIN"


def test_parse_range() -> None:
    assert domains.parse_range("40-49") == range(40, 50)
    assert domains.parse_range(" 7 ") == range(7, 8)
    for bad in ("x", "5-2", "1-2-3", "0-300"):
        with pytest.raises(domains.DomainChoiceError, match=domains.RANGE_VAR):
            domains.parse_range(bad)


def test_the_users_choice_wins() -> None:
    both = {domains.RANGE_VAR: "60-62", "ROS_DOMAIN_ID": "9"}
    assert domains.allowed_domains(both)[0] == range(60, 63)
    assert domains.allowed_domains({"ROS_DOMAIN_ID": "9"})[0] == range(9, 10)
    assert domains.allowed_domains({})[0] == range(1, 101)
    with pytest.raises(domains.DomainChoiceError, match="ROS_DOMAIN_ID='robot'"):
        domains.allowed_domains({"ROS_DOMAIN_ID": "robot"})


def test_a_held_domain_is_skipped_and_all_held_fails() -> None:
    with (domains.hold_domain(range(201, 203), "test") as first,
          domains.hold_domain(range(201, 203), "test") as second):
        assert (first, second) == (201, 202)
        with (pytest.raises(domains.DomainChoiceError, match="every one is held"),
              domains.hold_domain(range(201, 203), "test")):
            pass


@pytest.mark.skipif(EXPECT not in os.environ, reason="run by the tests below")
def test_inner_domain(ros_domain: int) -> None:
    assert ros_domain == int(os.environ[EXPECT])
    assert os.environ["ROS_DOMAIN_ID"] == os.environ[EXPECT]


def _suite(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    base = {k: v for k, v in os.environ.items()
            if k not in ("ROS_DOMAIN_ID", domains.RANGE_VAR)}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider",
         f"{__file__}::test_inner_domain"],
        cwd=REPO, env={**base, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", **env},
        capture_output=True, text=True, timeout=120)


def test_an_exported_domain_is_the_tests_domain() -> None:
    res = _suite({"ROS_DOMAIN_ID": "57", EXPECT: "57"})
    assert res.returncode == 0, res.stdout + res.stderr
    assert "ROS domains: 57..57 (ROS_DOMAIN_ID=57" in res.stdout


def test_a_given_range_is_kept_to() -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.bind(("127.0.0.1", domains.PORT_BASE + 211))  # another run holds 211
    except OSError:
        pytest.skip("domain 211 is held by another run on this machine")
    try:
        res = _suite({domains.RANGE_VAR: "211-212", "ROS_DOMAIN_ID": "3", EXPECT: "212"})
        assert res.returncode == 0, res.stdout + res.stderr
        full = _suite({domains.RANGE_VAR: "211", EXPECT: "211"})
        assert full.returncode == 1
        assert "no free ROS domain for the test" in full.stdout
    finally:
        sock.close()
