"""When 24 separate Range readings make a complete scan (fuzzy_avoid.core.scan_assembler)."""

from __future__ import annotations

import math

import pytest

from fuzzy_avoid.core.scan_assembler import ScanAssembler, stamp_faults


def _feed(asm: ScanAssembler, stamp: float, now: float, values: list[float] | None = None,
          order: list[int] | None = None) -> list[bool]:
    order = list(range(24)) if order is None else order
    vals = values or [1.0] * 24
    return [asm.add(k, vals[k], stamp, now) for k in order]


def test_complete_exactly_at_the_last_sonar_of_a_scan() -> None:
    asm = ScanAssembler()
    done = _feed(asm, 1.0, 10.0, values=[float(k) for k in range(24)])
    assert done == [False] * 23 + [True]
    scan = asm.take()
    assert scan.ranges == tuple(float(k) for k in range(24))
    assert scan.stamp == 1.0
    assert not asm.complete()
    assert asm.missing() == list(range(1, 25))


def test_any_arrival_order() -> None:
    asm = ScanAssembler()
    order = [23, 0, 5, *[k for k in range(24) if k not in (23, 0, 5)]]
    assert _feed(asm, 2.0, 0.0, order=order)[-1]


def test_repeats_with_the_same_stamp_do_not_make_a_new_scan() -> None:
    """The lockstep simulator re-publishes the waiting scan with the same stamp."""
    asm = ScanAssembler()
    assert _feed(asm, 5.0, 0.0)[-1]
    asm.take()
    assert not any(_feed(asm, 5.0, 0.1))  # re-published: same stamp
    assert _feed(asm, 5.3, 0.2)[-1]  # the next step's scan


def test_drivers_with_staggered_stamps_and_stamp_resets() -> None:
    asm = ScanAssembler()
    assert [asm.add(k, 1.0, 100.0 + 0.01 * k, 0.0) for k in range(24)][-1]
    assert asm.take().stamp == pytest.approx(100.23)
    assert _feed(asm, 0.5, 0.3)[-1]  # a simulator reset restarts its clock: still new
    asm.take()
    assert _feed(asm, 0.0, 0.6)[-1]  # unstamped driver: arrival order decides
    asm.take()
    assert _feed(asm, 0.0, 0.9)[-1]


def test_a_sonar_counts_once_per_scan() -> None:
    asm = ScanAssembler()
    for _ in range(5):
        assert not asm.add(3, 1.0, 1.0, 0.0)
    assert asm.missing() == [k for k in range(1, 25) if k != 4]


def test_staleness_is_when_a_stamp_last_advanced() -> None:
    asm = ScanAssembler()
    assert not asm.heard
    assert asm.stale(0.0, 1.0) == list(range(1, 25))  # never heard: stale
    asm.add(0, 1.0, 1.0, 0.0)  # armed by the first reading: the others have a timeout
    assert asm.stale(0.5, 1.0) == [] and asm.stale(1.5, 1.0) == list(range(1, 25))
    _feed(asm, 1.0, 0.0)
    asm.take()
    assert asm.heard
    for k in range(24):
        if k != 4:
            asm.add(k, 1.0, 2.0, 2.0)
    assert asm.stale(2.5, 0.9) == [5]
    assert asm.oldest_advance() == 0.0
    asm.add(4, 1.0, 1.0, 2.4)  # a repeat of its old stamp keeps nothing alive
    assert asm.stale(2.5, 0.9) == [5]
    asm.add(4, 1.0, 2.0, 2.45)  # a new stamp does
    assert asm.stale(2.5, 0.9) == []


def test_a_frozen_stamp_goes_stale_like_a_silent_sonar() -> None:
    """A driver that reuses one stamp: one decision, then every sonar is stale."""
    asm = ScanAssembler()
    _feed(asm, 5.0, 0.0)
    asm.take()
    for t in (0.3, 0.6, 0.9, 1.2):
        for k in range(24):
            assert not asm.add(k, 0.5, 5.0, t)  # never a second scan
    assert asm.stale(1.2, 0.9) == list(range(1, 25))
    # one frozen sonar among fresh ones: that one
    asm = ScanAssembler()
    for step in range(5):
        for k in range(24):
            asm.add(k, 1.0, 5.0 if k == 6 else 1.0 + step, 0.3 * step)
        if asm.complete():
            asm.take()
    assert asm.stale(1.2, 0.9) == [7]


def test_zero_stamps_fall_back_to_arrival() -> None:
    asm = ScanAssembler()
    for t in (0.0, 0.3, 0.6):
        for k in range(24):
            asm.add(k, 1.0, 0.0, t)
    assert asm.stale(0.7, 0.5) == []


def test_rebase_moves_every_time_to_the_new_clock() -> None:
    asm = ScanAssembler()
    _feed(asm, 1.0, 1000.0)
    asm.rebase(3.0)
    assert asm.stale(3.5, 0.9) == [] and asm.stale(4.0, 0.9) == list(range(1, 25))


def test_raw_values_are_kept() -> None:
    asm = ScanAssembler()
    vals = [math.nan, math.inf, -math.inf, -5.0, 1e308] + [1.0] * 19
    _feed(asm, 1.0, 0.0, values=vals)
    got = asm.take().ranges
    assert math.isnan(got[0]) and got[1:5] == (math.inf, -math.inf, -5.0, 1e308)


def test_bad_index() -> None:
    asm = ScanAssembler()
    with pytest.raises(IndexError):
        asm.add(24, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        ScanAssembler(0)


# -- issue 20: stamps that do not advance, two publishers, stamp ages ------------------------


def test_a_sonar_flipping_between_two_frozen_stamps_is_contested() -> None:
    """Each step back of its stamps is a conflict: a sonar flipping between two frozen
    stamps is contested (its readings cannot be told apart from another source's)."""
    asm = ScanAssembler()
    for step in range(8):
        t = 0.3 * step
        for k in range(24):
            stamp = (5.0 if step % 2 == 0 else 5.3) if k == 7 else 1.0 + t
            asm.add(k, 1.0, stamp, t)
        if asm.complete():
            asm.take()
    assert asm.contested(2.0, 0.9) == [8]


def test_two_publishers_on_one_topic_are_contested_a_restart_is_not() -> None:
    asm = ScanAssembler()
    # one publisher restarting: its sequence numbers and stamps start again, once
    for k in range(24):
        asm.add(k, 1.0, 100.0, 0.0, sequence=500)
    for k in range(24):
        asm.add(k, 1.0, 0.3, 0.1, sequence=1)
    for k in range(24):
        asm.add(k, 1.0, 0.6, 0.2, sequence=2)
    assert asm.contested(0.3, 0.9) == []
    # a second publisher on s05 (its own count, its own stamps): the counts interleave
    for i in range(4):
        asm.add(4, 1.0, 0.9 + 0.3 * i, 0.3 + 0.1 * i, sequence=3 + i)
        asm.add(4, math.inf, 0.9 + 0.3 * i, 0.35 + 0.1 * i, sequence=1 + i)
    assert asm.contested(0.7, 0.9) == [5]
    assert asm.contested(2.0, 0.9) == []  # quiet for the window: usable again
    # without sequence numbers: the same stamp with another value is a conflict too
    asm = ScanAssembler()
    for i in range(3):
        asm.add(6, 1.0, 2.0 + i, 0.1 * i)
        asm.add(6, math.inf, 2.0 + i, 0.1 * i + 0.05)
    assert asm.contested(0.3, 0.9) == [7]
    # the lockstep simulator's re-published scans (same stamp, same value) are not
    asm = ScanAssembler()
    for i in range(5):
        asm.add(6, math.nan, 2.0, 0.1 * i, sequence=i + 1)
    assert asm.contested(0.5, 0.9) == []


def test_restart_forgets_the_old_time_line() -> None:
    asm = ScanAssembler()
    _feed(asm, 100.0, 100.0)
    asm.take()
    asm.restart(70.0)  # the caller's clock jumped back 30 s
    assert not asm.complete() and asm.stale(70.5, 0.9) == []
    assert asm.stale(71.0, 0.9) == list(range(1, 25))  # silent sonars go stale from now
    assert _feed(asm, 70.3, 70.4)[-1]  # stamps of the new time line are new readings
    assert asm.contested(70.5, 0.9) == []
    scan = asm.take()
    assert scan.stamps == (70.3,) * 24


def test_stamp_faults_judge_every_sonar_on_the_clock_or_none() -> None:
    stamps = (10.0,) * 20 + (5.0, 41.0, 0.0, 10.1)
    faults = stamp_faults(stamps, 10.2, 0.9, 0.5, 60.0)
    assert faults == ([21], [22])  # 5.2 s old; 30.8 s ahead; a zero stamp is not judged
    assert stamp_faults((5.0,) * 24, 1e9, 0.9, 0.5, 60.0) is None  # another time base
    assert stamp_faults((0.0,) * 24, 10.0, 0.9, 0.5, 60.0) is None
    # one on the clock is enough: then the far one is judged too
    assert stamp_faults((10.0,) + (1e6,) * 23, 10.0, 0.9, 0.5, 60.0) == ([], list(range(2, 25)))
