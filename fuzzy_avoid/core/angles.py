"""Planar angles and their quaternions (REP 103: counter-clockwise about z is positive)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles wrapped into (-pi, pi]."""
    arr = np.asarray(a, dtype=np.float64)
    return np.asarray(np.pi - np.mod(np.pi - arr, 2.0 * np.pi))


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z of a unit quaternion (its yaw), in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_of_yaw(yaw: float) -> tuple[float, float]:
    """(z, w) of the unit quaternion of a rotation by ``yaw`` about z (x = y = 0)."""
    return math.sin(yaw / 2.0), math.cos(yaw / 2.0)


__all__ = ["quaternion_of_yaw", "wrap_angle", "yaw_of_quaternion"]
