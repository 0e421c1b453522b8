"""Sonar artifacts of real ultrasonic rings, for the simulator (all off by default).

The exact cone geometry of :mod:`sim_node.sonar` is what an ideal sonar would read.  Real
ones do not, in four well-documented ways; each is a setting of :class:`SonarArtifacts`:

* **Specular misses** (``specular_angle``, degrees; 90 = off).  A smooth wall reflects the
  burst like a mirror: met at a large angle of incidence, the echo goes away from the
  transducer and none comes back, so the wall is not seen at all (Kuc & Siegel 1987;
  Leonard & Durrant-Whyte 1992, ch. 2; Borenstein & Koren 1988).  Here a wall or polygon
  edge is invisible to a sonar when the angle between the sonar's axis and the wall's
  normal exceeds ``specular_angle``; the sonar then reads the next obstacle in its cone,
  or +inf.  Discs (posts, bins, legs) always echo: a convex surface has a patch facing
  the transducer next to its nearest point.  Corners and wall ends, which real rings see
  over a wider range of angles than walls (Leonard & Durrant-Whyte), are not given echoes
  of their own: this errs toward more misses, never fewer.
* **Dropouts** (``dropout``, a probability).  A reading is lost -- a weak echo under the
  detection threshold, a missed interrupt -- and reads +inf (no echo within range),
  independently for every sonar of every scan.
* **Crosstalk** (``crosstalk``, a probability).  A sonar hears the burst of a neighbour in
  the ring; its receiver ends the measurement at the first echo above threshold, so a
  neighbour's echo that arrives before its own is read as its own (Borenstein & Koren
  1995, on crosstalk in rings fired in quick succession).  With this probability per sonar
  and scan, sonar k reads min(own, neighbour's) with the neighbour k - 1 or k + 1 (equally
  likely); a sonar whose own echo was lost (specular, out of range) then reads the
  neighbour's echo.  It acts on the distances before the noise.
* **Late delivery** (``delay`` scans, on the sonars ``delayed``: numbers 1..24, none = all).
  Readings that reach the consumer late -- a slow bus, a relay -- still carry the stamp of
  their measurement.  A delayed sonar delivers the reading measured ``delay`` scans before
  (before ``delay`` scans have been taken: the first one); the simulators say how old each
  delivered reading is (``scan_age``), which is how ``sim_node`` stamps it.

Order in a scan: geometry with specular misses -> crosstalk -> noise and REP 117 limits
(:func:`sim_node.sonar.rep117_in_place`) -> dropouts -> late delivery.  Crosstalk and
dropouts draw from a generator of their own (seeded from the simulator's seed), so turning
them on leaves the noise of every reading as it was; one robot and a batch of one draw the
same numbers.

References: R. Kuc and M. W. Siegel, "Physically based simulation model for acoustic sensor
robot navigation", IEEE Trans. PAMI 9(6), 1987; J. J. Leonard and H. F. Durrant-Whyte,
*Directed Sonar Sensing for Mobile Robot Navigation*, Kluwer, 1992; J. Borenstein and
Y. Koren, "Obstacle avoidance with ultrasonic sensors", IEEE J. Robotics and Automation
4(2), 1988, and "Error eliminating rapid ultrasonic firing for mobile robot obstacle
avoidance", IEEE Trans. Robotics and Automation 11(1), 1995.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import SONAR_COUNT
from fuzzy_avoid.errors import InputError

Floats = NDArray[np.float64]
_INF = np.array(np.inf)


@dataclass(frozen=True)
class SonarArtifacts:
    """Which artifacts a simulator adds to its readings (see the module docstring).

    The defaults add none: readings are then exactly those of the ideal sonar.
    """

    specular_angle: float = 90.0  # deg: walls met beyond this incidence give no echo
    dropout: float = 0.0  # probability that a reading is lost (+inf)
    crosstalk: float = 0.0  # probability that a sonar takes a neighbour's earlier echo
    delay: int = 0  # scans the readings of the delayed sonars arrive late
    delayed: tuple[int, ...] = ()  # sonar numbers 1..24 delivered late; () = all

    def __post_init__(self) -> None:
        for name, low, high in (("specular_angle", 0.0, 90.0), ("dropout", 0.0, 1.0),
                                ("crosstalk", 0.0, 1.0)):
            value = getattr(self, name)
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value) or not low <= value <= high):
                raise InputError(f"sonar artifacts: {name} must be a number in "
                                 f"[{low:g}, {high:g}], got {value!r}")
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise InputError(f"sonar artifacts: delay must be a whole number of scans >= 0, "
                             f"got {self.delay!r}")
        bad = [k for k in self.delayed
               if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= SONAR_COUNT]
        if bad or len(set(self.delayed)) != len(self.delayed):
            raise InputError(f"sonar artifacts: delayed must name distinct sonars 1..{SONAR_COUNT}"
                             f", got {list(self.delayed)!r}")

    @property
    def specular_cos(self) -> float | None:
        """cos(specular_angle): a wall is missed where |cos(incidence)| is below it; None
        when specular misses are off."""
        return None if self.specular_angle >= 90.0 else math.cos(math.radians(self.specular_angle))

    @property
    def active(self) -> bool:
        """Whether any artifact is on."""
        return bool(self.specular_cos is not None or self.dropout or self.crosstalk
                    or self.delay)

    def delay_mask(self) -> NDArray[np.bool_]:
        """(24,) which sonars are delivered late (all when ``delayed`` is empty)."""
        mask = np.zeros(SONAR_COUNT, dtype=bool)
        if self.delay:
            if self.delayed:
                mask[[k - 1 for k in self.delayed]] = True
            else:
                mask[:] = True
        return mask

    def describe(self) -> str:
        """One line for logs and experiment reports."""
        if not self.active:
            return "no sonar artifacts"
        parts = []
        if self.specular_cos is not None:
            parts.append(f"specular misses beyond {self.specular_angle:g} deg incidence")
        if self.dropout:
            parts.append(f"{100 * self.dropout:g} % dropouts")
        if self.crosstalk:
            parts.append(f"{100 * self.crosstalk:g} % crosstalk")
        if self.delay:
            which = (f"sonars {format_sonars(self.delayed)}" if self.delayed
                     else "all sonars")
            parts.append(f"{which} {self.delay} scans late")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """The settings as plain JSON values."""
        out = asdict(self)
        out["delayed"] = list(self.delayed)
        return out


#: No artifacts: the ideal sonar.
NO_ARTIFACTS = SonarArtifacts()
#: The set `fuzzy-avoid experiment generalize --artifacts` measures under (issue 20's
#: target): specular misses beyond 60 deg of incidence, 5 % dropouts, 5 % crosstalk.
MEASURED_ARTIFACTS = SonarArtifacts(specular_angle=60.0, dropout=0.05, crosstalk=0.05)


def parse_sonars(text: str) -> tuple[int, ...]:
    """Sonar numbers from text like ``'5-11,19'`` ('' = none); raises InputError."""
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        lo, _, hi = part.partition("-")
        try:
            first, last = int(lo), int(hi) if hi else int(lo)
        except ValueError:
            raise InputError(f"sonars: {part!r} is not a number or a range like 5-11") from None
        if not 1 <= first <= last <= SONAR_COUNT:
            raise InputError(f"sonars: {part!r} is not within 1..{SONAR_COUNT}")
        out += range(first, last + 1)
    if len(set(out)) != len(out):
        raise InputError(f"sonars: {text!r} names a sonar twice")
    return tuple(out)


def format_sonars(sonars: tuple[int, ...]) -> str:
    """The inverse of :func:`parse_sonars` for sorted runs, e.g. (5, 6, 7, 19) -> '5-7,19'."""
    runs: list[list[int]] = []
    for k in sorted(sonars):
        if runs and k == runs[-1][-1] + 1:
            runs[-1].append(k)
        else:
            runs.append([k])
    return ",".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else f"{r[0]}" for r in runs)


class ArtifactChannel:
    """The state of one simulator's artifacts: their generator and the delay line.

    ``seed`` is the simulator's seed (the channel's own stream is drawn from it).
    """

    def __init__(self, artifacts: SonarArtifacts, seed: int | None) -> None:
        self.artifacts = artifacts
        self._rng = np.random.default_rng(None if seed is None else [seed, 2])
        self._mask = artifacts.delay_mask()
        self._line: deque[Floats] = deque(maxlen=artifacts.delay + 1)
        #: per sonar (24,): scans since the reading last delivered was measured
        self.age = np.zeros(SONAR_COUNT, dtype=np.intp)

    def crosstalk(self, raw: Floats) -> Floats:
        """Distances (..., 24) with some sonars taking a neighbour's earlier echo."""
        q = self.artifacts.crosstalk
        if not q:
            return raw
        u = self._rng.random(raw.shape)
        out = raw.copy()
        for side, heard in ((u < 0.5 * q, 1), ((u >= 0.5 * q) & (u < q), -1)):
            # np.roll by +1 puts sonar k - 1's distance at k (the ring is closed)
            np.putmask(out, side, np.minimum(raw, np.roll(raw, heard, axis=-1)))
        return out

    def deliver(self, readings: Floats) -> Floats:
        """REP 117 readings (..., 24) as delivered: dropouts, then the delay line."""
        p = self.artifacts.dropout
        if p:
            np.putmask(readings, self._rng.random(readings.shape) < p, _INF)
        if not self.artifacts.delay:
            return readings
        self._line.append(readings.copy())
        oldest = self._line[0]
        out = readings.copy()
        out[..., self._mask] = oldest[..., self._mask]
        self.age = np.where(self._mask, len(self._line) - 1, 0).astype(np.intp)
        return out


__all__ = [
    "MEASURED_ARTIFACTS",
    "NO_ARTIFACTS",
    "ArtifactChannel",
    "SonarArtifacts",
    "format_sonars",
    "parse_sonars",
]
