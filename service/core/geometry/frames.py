"""Where the table is: up axes, plane normals, row formats, and the in-plane coordinates.

Tools hand over points in their own axes. Every frame here is right-handed, and the cloth is
*seen from above*: looking down the up axis, from its positive side. 3D points are mapped to
table coordinates (u, v) with u x v = up, so that a counter-clockwise turn seen from above is
a positive orientation determinant in any right-handed frame; a proper rotation of the whole
frame (the points and the up axis together) never changes a sign.

The six axis choices are coordinate selections, exact for any float input (a negation is
exact):

========  ===========  =========================
``up``    (u, v)       e.g.
========  ===========  =========================
``z``     (x, y)       ROS, Open3D, MuJoCo, Isaac
``-z``    (x, -y)      a camera looking up
``y``     (x, -z)      SoftGym / PyFleX, Unity
``-y``    (x, z)
``x``     (y, z)
``-x``    (y, -z)
========  ===========  =========================

An explicit ``normal`` (a, b, c) that is a positive multiple of an axis is the same coordinate
selection. Any other normal goes through a float rotation onto the basis (u, v, w) with
w = normal / |normal|, u = the x axis (the y axis when w is close to x) made orthogonal to w,
v = w x u: then the signs are exact *for the projected floats*, which may differ from the
signs of the exact projection when a triple is within rounding error of a wall. Choose an axis
when the data has one.

Rows: (N, 2) and (N, 3) rows are points; (N, 4) rows need ``row_format="xyzw"`` (SoftGym /
PyFleX particles: x, y, z, inverse mass; the 4th column is ignored). Rows of 4 are never
guessed.

>>> to_plane([[1.0, 2.0, 3.0]]).tolist()
[[1.0, 2.0]]
>>> to_plane([[1.0, 2.0, 3.0]], up="y").tolist()
[[1.0, -3.0]]
>>> to_plane([[1.0, 2.0, 3.0, 0.5]], up="y", row_format="xyzw").tolist()
[[1.0, -3.0]]
>>> plane_warnings([[0, 0, 0], [1, 0.01, 0], [1, 0.02, 1], [0, 0.01, 1]], up="z")
['the points spread 1 along the up axis z but only 0.02 along y: they do not lie roughly in the table plane; did you mean up: y (or -y)?']
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput
from .orientation import exact_values

__all__ = [
    "exact_plane",
    "AXES",
    "ROW_FORMATS",
    "check_up",
    "rows_to_points",
    "to_plane",
    "plane_basis",
    "plane_warnings",
    "column_span",
]

#: up axis -> ((column, sign) of u, (column, sign) of v); u x v = up, right-handed
AXES: dict[str, tuple[tuple[int, float], tuple[int, float]]] = {
    "z": ((0, 1.0), (1, 1.0)),
    "-z": ((0, 1.0), (1, -1.0)),
    "y": ((0, 1.0), (2, -1.0)),
    "-y": ((0, 1.0), (2, 1.0)),
    "x": ((1, 1.0), (2, 1.0)),
    "-x": ((1, 1.0), (2, -1.0)),
}
#: up axis -> (column, sign) of the up vector w = u x v
_AXIS_VECTOR = {"z": (2, 1.0), "-z": (2, -1.0), "y": (1, 1.0), "-y": (1, -1.0), "x": (0, 1.0), "-x": (0, -1.0)}
_NAMES = "xyz"
#: accepted row formats and their row lengths
ROW_FORMATS = {"xy": 2, "xyz": 3, "xyzw": 4}


def check_up(up=None, normal=None) -> str | np.ndarray:
    """The frame to use: an axis name, or a unit normal (float64) that is no axis.

    ``up`` and ``normal`` are exclusive; neither means ``"z"``. A normal along an axis becomes
    that axis name (so the projection is an exact coordinate selection).
    """
    if up is not None and normal is not None:
        raise InvalidInput("give 'up' or 'normal', not both")
    if normal is None:
        if up is None:
            return "z"
        if not isinstance(up, str) or up not in AXES:
            raise InvalidInput(f"up must be one of {', '.join(AXES)}; got {up!r}")
        return up
    nrm = np.asarray(normal, dtype=np.float64)
    if nrm.shape != (3,) or not np.isfinite(nrm).all() or not np.any(nrm):
        raise InvalidInput("normal must be a nonzero finite 3-vector [a, b, c]")
    nonzero = np.flatnonzero(nrm)
    if nonzero.size == 1:
        axis = _NAMES[int(nonzero[0])]
        return axis if nrm[nonzero[0]] > 0 else "-" + axis
    nrm = nrm / np.abs(nrm).max()  # no overflow in the norm for huge components
    return nrm / np.linalg.norm(nrm)


def plane_basis(frame) -> np.ndarray:
    """(3, 3) rows u, v, w: the right-handed basis of a frame from :func:`check_up`."""
    if isinstance(frame, str):
        out = np.zeros((3, 3))
        (cu, su), (cv, sv) = AXES[frame]
        out[0, cu], out[1, cv] = su, sv
        cw, sw = _AXIS_VECTOR[frame]
        out[2, cw] = sw
        return out
    w = np.asarray(frame, dtype=np.float64)
    seed = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = seed - w * (seed @ w)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(w, u), w])


def rows_to_points(rows, row_format=None) -> np.ndarray:
    """(..., N, 2|3) float64 points from rows of 2, 3 or (with ``row_format="xyzw"``) 4 numbers."""
    try:
        p = np.asarray(rows, dtype=np.float64) if not isinstance(rows, np.ndarray) else rows.astype(np.float64, copy=False)
    except OverflowError:  # a Python int beyond the float range
        raise InvalidInput(
            "a coordinate is beyond the float range (|v| > 1.8e308): scale the points down "
            "(orientation_signs takes integers of any size)"
        ) from None
    if p.ndim < 2:
        raise InvalidInput(f"points must be rows of numbers, shape (N, 2), (N, 3) or (N, 4); got shape {list(p.shape)}")
    width = p.shape[-1]
    if row_format is not None:
        if row_format not in ROW_FORMATS:
            raise InvalidInput(f"row_format must be one of {', '.join(ROW_FORMATS)}; got {row_format!r}")
        if width != ROW_FORMATS[row_format]:
            raise InvalidInput(
                f"row_format {row_format} means rows of {ROW_FORMATS[row_format]} numbers; got rows of {width}"
            )
        return p[..., :3] if width == 4 else p
    if width == 4:
        raise InvalidInput(
            'rows of 4 numbers: pass "row_format": "xyzw" for x, y, z, w rows (SoftGym / PyFleX '
            "particles: x, y, z, inverse mass; the 4th column is ignored), or send [x, y] or [x, y, z] rows"
        )
    if width not in (2, 3):
        raise InvalidInput(f"a point is [x, y] or [x, y, z] (or [x, y, z, w] with row_format xyzw); got rows of {width}")
    return p


def to_plane(rows, up=None, normal=None, row_format=None) -> np.ndarray:
    """(..., N, 2) table coordinates of rows (..., N, 2|3|4) seen from above (see the module).

    2D points are already table coordinates: they accept ``up="z"`` (or nothing) only.
    """
    p = rows_to_points(rows, row_format)
    if not np.isfinite(p).all():
        raise InvalidInput("coordinates must be finite numbers (no NaN or infinity)")
    frame = check_up(up, normal)
    if p.shape[-1] == 2:
        if normal is not None or frame != "z":
            raise InvalidInput("'up' and 'normal' apply to 3D points; 2D points are already in the table plane")
        return p
    if isinstance(frame, str):
        (cu, su), (cv, sv) = AXES[frame]
        out = np.empty(p.shape[:-1] + (2,))
        out[..., 0] = p[..., cu] if su > 0 else -p[..., cu]
        out[..., 1] = p[..., cv] if sv > 0 else -p[..., cv]
        return out
    basis = plane_basis(frame)
    return np.stack([p @ basis[0], p @ basis[1]], axis=-1)


def exact_plane(rows, up=None, normal=None, row_format=None) -> np.ndarray | None:
    """Table coordinates holding exactly the numbers given, or None when float64 holds them
    (then :func:`to_plane` is exact already for an axis frame).

    For integer rows beyond 2**53 (any integer dtype, Python ints of any size, or floats mixed
    with them), an axis frame selects and negates coordinates exactly (an integer or object
    array); a ``normal`` that is no axis would round them, so it is refused.
    """
    p = exact_values(rows)
    if p.dtype.kind == "f":
        return None
    if p.dtype.kind in "iu":
        if not p.size or (-(2**53) <= int(p.min()) and int(p.max()) <= 2**53):
            return None
        p = p.astype(object)
    if p.ndim < 2:
        return None  # rows_to_points says what is wrong
    width = p.shape[-1]
    if row_format == "xyzw" and width == 4:
        p, width = p[..., :3], 3
    frame = check_up(up, normal)
    if width == 2:
        return p if (normal is None and frame == "z") else None
    if width != 3:
        return None
    if not isinstance(frame, str):
        raise InvalidInput(
            "integer coordinates beyond 2**53 cannot be projected along a normal that is no axis without "
            "rounding: give up (an axis) or 2D points, or scale the integers down"
        )
    (cu, su), (cv, sv) = AXES[frame]
    out = np.empty(p.shape[:-1] + (2,), dtype=object)
    out[..., 0] = p[..., cu] if su > 0 else -p[..., cu]
    out[..., 1] = p[..., cv] if sv > 0 else -p[..., cv]
    return out


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def column_span(p: np.ndarray) -> np.ndarray:
    """max - min of each column of an (N, d) array, one column at a time (``p.max(axis=0)``
    over rows of 2 or 3 is about ten times slower); zeros when there are no rows.

    >>> column_span(np.array([[0.0, 5.0], [2.0, -1.0], [1.0, 0.0]])).tolist()
    [2.0, 6.0]
    """
    if p.shape[0] == 0:
        return np.zeros(p.shape[1])
    return np.array([float(c.max() - c.min()) for c in p.T])


def plane_warnings(rows, up=None, normal=None, row_format=None) -> list[str]:
    """Warnings (strings) when 3D points do not look like a cloth lying in the chosen plane.

    The spread (max - min) along the up axis should not exceed the spread along either in-plane
    axis; when it does, the warning names the axis of least spread as the likely up axis.
    """
    p = rows_to_points(rows, row_format)
    if p.shape[-1] != 3 or p.shape[-2] < 3:
        return []
    p = p.reshape(-1, 3)
    frame = check_up(up, normal)
    if isinstance(frame, str):  # u, v, w are signed columns: their spreads are the columns'
        axis_spread = column_span(p)
        (cu, _), (cv, _) = AXES[frame]
        spread = axis_spread[[cu, cv, _AXIS_VECTOR[frame][0]]]
    else:  # elementwise, not p @ basis.T: a BLAS call on a busy machine can stall on its threads
        spread = np.array([float(c.max() - c.min()) for c in (p[:, 0] * b[0] + p[:, 1] * b[1] + p[:, 2] * b[2] for b in plane_basis(frame))])
    if not spread[2] > min(spread[0], spread[1]):
        return []
    name = frame if isinstance(frame, str) else "normal " + str([round(float(x), 3) for x in frame])
    if not isinstance(frame, str):
        axis_spread = column_span(p)
    if isinstance(frame, str):
        inplane = 0 if spread[0] < spread[1] else 1
        col = AXES[frame][inplane][0]
        low_name, low = _NAMES[col], axis_spread[col]
    else:
        low_name, low = ("u", "v")[int(spread[1] < spread[0])], min(spread[0], spread[1])
    best = int(np.argmin(axis_spread))
    hint = f"did you mean up: {_NAMES[best]} (or -{_NAMES[best]})?"
    return [
        f"the points spread {_fmt(spread[2])} along the up axis {name} but only {_fmt(low)} along "
        f"{low_name}: they do not lie roughly in the table plane; {hint}"
    ]
