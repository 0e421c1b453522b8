"""The progress line's ETA is honest: the work left at the recent rate, not counting work done
before a resume, and no guess before any work is done."""

from __future__ import annotations

import io

import pytest

from fuzzy_avoid.progress import Progress, format_duration


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def _bar(total: int, **kw: object) -> tuple[Progress, Clock, io.StringIO]:
    clock, out = Clock(), io.StringIO()
    return Progress(total, "job", stream=out, interval=0.0, clock=clock, **kw), clock, out


def test_a_resumed_run_counts_only_its_own_work() -> None:
    bar, clock, out = _bar(120_000, start=100_000)  # resumed at step 100 000
    clock.t += 10.0
    bar.update(101_000)  # 1000 steps in 10 s: 19 000 left = 190 s
    assert bar.eta(101_000) == pytest.approx(190.0)
    assert "eta 3m10s" in out.getvalue()


def test_no_eta_before_any_work() -> None:
    bar, clock, out = _bar(100, start=40)
    clock.t += 5.0
    bar.update(40)
    assert bar.eta(40) is None and "eta ?" in out.getvalue()


def test_the_eta_follows_a_change_of_pace() -> None:
    """A slow first phase (the guarded runs of table7) must not set the pace of the rest."""
    bar, clock, _ = _bar(10_000)
    for _ in range(120):  # 120 s at 10 units/s
        clock.t += 1.0
        bar.update(int(bar._samples[-1][1]) + 10)
    done = 1200
    for _ in range(60):  # then 60 s at 100 units/s
        clock.t += 1.0
        done += 100
        bar.update(done)
    left = 10_000 - done
    # the whole run's mean rate (7200 units / 180 s = 40/s) would say 70 s
    assert bar.eta(done) == pytest.approx(left / 100, rel=0.05)


def test_a_steady_rate_gives_the_true_time_left() -> None:
    bar, clock, _ = _bar(600)
    for k in range(1, 301):
        clock.t += 0.5
        bar.update(k)
    assert bar.eta(300) == pytest.approx(150.0)


def test_the_final_line_has_no_eta() -> None:
    bar, clock, out = _bar(10)
    clock.t += 3725.0
    bar.close(10, collisions=2)
    last = out.getvalue().splitlines()[-1]
    assert last.startswith("job [####################] 10/10  1h02m") and "eta" not in last
    assert "collisions 2" in last


@pytest.mark.parametrize(("seconds", "text"), [(0.4, "0s"), (59.6, "1m00s"), (605, "10m05s"),
                                               (10_800, "3h00m")])
def test_durations_are_short(seconds: float, text: str) -> None:
    assert format_duration(seconds) == text
