"""Paths for grasped vertices: arcs, rotations about an axis, straight moves.

Each function returns a :data:`service.sim.cloth.Segment`: given the grasped vertices' start
positions (K,3) it gives their positions as a function of time and the segment's duration.
Every segment is timed with a minimum-jerk profile (zero velocity and acceleration at both
ends) and lasts just long enough that no grasped vertex moves faster than ``speed`` m/s.
"""

from __future__ import annotations

import numpy as np

__all__ = ["arc", "rotate", "translate", "rotation_matrix"]

_PEAK = 1.875  # the minimum-jerk profile's peak speed over its mean speed


def _profile(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (radians, right-handed) about the unit vector ``axis``."""
    x, y, z = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def arc(goal: np.ndarray, height: float | np.ndarray, speed: float):
    """From the start to ``goal`` (K,3) in a straight line seen from above, raised by
    ``height * sin(pi s)`` (per vertex if an array) on the way."""
    goal = np.asarray(goal, dtype=np.float64)

    def segment(start: np.ndarray):
        start = np.asarray(start, dtype=np.float64)
        h = np.broadcast_to(np.asarray(height, dtype=np.float64), (len(start),))[:, None]
        lift = np.array([0.0, 0.0, 1.0])

        def at_s(s):
            return start + (goal - start) * s + h * np.sin(np.pi * s) * lift

        samples = np.stack([at_s(s) for s in np.linspace(0, 1, 65)])
        length = np.linalg.norm(np.diff(samples, axis=0), axis=2).sum(axis=0).max()
        duration = max(_PEAK * length / speed, 1e-9)
        return (lambda t: at_s(_profile(t / duration))), duration

    return segment


def rotate(point: np.ndarray, axis: np.ndarray, angle: float, speed: float):
    """Rigidly about the line through ``point`` along ``axis`` by ``angle`` radians."""
    point = np.asarray(point, dtype=np.float64)
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)

    def segment(start: np.ndarray):
        rel = np.asarray(start, dtype=np.float64) - point
        radial = rel - np.outer(rel @ axis, axis)
        rmax = float(np.linalg.norm(radial, axis=1).max())
        duration = max(_PEAK * abs(angle) * rmax / speed, 1e-9)

        def at(t):
            r = rotation_matrix(axis, angle * _profile(t / duration))
            return point + rel @ r.T

        return at, duration

    return segment


def translate(delta: np.ndarray, speed: float):
    """Straight by ``delta`` (3,)."""
    delta = np.asarray(delta, dtype=np.float64)

    def segment(start: np.ndarray):
        start = np.asarray(start, dtype=np.float64)
        duration = max(_PEAK * float(np.linalg.norm(delta)) / speed, 1e-9)
        return (lambda t: start + delta * _profile(t / duration)), duration

    return segment
