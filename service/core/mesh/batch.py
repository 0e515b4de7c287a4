"""The m = 5 distributions of many poses of one mesh at once (the planner's and the noise's kernel).

A planner scores hundreds of candidate poses of the same mesh (same vertex count, same corner
indices). Evaluating them one by one costs mostly Python overhead; this kernel evaluates a stack
(C, N, 2) in blocks of poses with the same float operations, the same exact fallback and the same
tolerance rule as :func:`service.core.mesh.distribution.vertex_signs` and :func:`service.core.mesh.distribution.bin_zones`,
so that each row's counts equal those of the one-pose path (a test checks it on every row).

Per pose the tolerance is ``tolerance`` times that pose's own bounding-box diagonal, as
:func:`service.core.mesh.distribution.absolute_tolerance` computes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..geometry.orientation import CCW_ERRBOUND_A, orientation_signs
from .distribution import CORNER_PAIRS, check_corners

__all__ = ["BatchCounts", "batch_counts", "BLOCK"]

#: poses per block: the (BLOCK, 6, N) buffers of a 629-vertex mesh stay in the cache (240 KB each)
BLOCK = 16
_TINY = 2.0**-400
_CORNER_TRIPLES = ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))
_HASH = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0xD6E8FEB86659FD93,
                  0xFF51AFD7ED558CCD, 0xC4CEB9FE1A85EC53], dtype=np.uint64)


@dataclass(frozen=True)
class BatchCounts:
    """Per pose: ``counts`` (C, K) over ``labels``; ``on_wall`` (C,) vertices not binned;
    ``corner_signs`` (C, 4) int8 (d_123, d_124, d_134, d_234); ``corner_near`` (C,) bool."""

    counts: np.ndarray
    on_wall: np.ndarray
    corner_signs: np.ndarray
    corner_near: np.ndarray


def _vertex_signs(ax, ay, bx, by, qx, qy, atol, bound, buf, bbuf, neg, near, huge: bool) -> tuple:
    """The float filter of :func:`service.core.mesh.distribution.orient` (the same operations) on
    corner pairs (b, 6, 1) against vertices (b, 1, N') in preallocated buffers: writes ``neg`` and
    the tolerance part of ``near`` (b, 6, N', all False on entry), and returns the undecided entries' indices and
    their 6 coordinates (the exact fallback runs once, for every block, in :func:`batch_counts`)."""
    shape = buf[0].shape
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        ux = np.subtract(ax, qx, out=buf[0])
        uy = np.subtract(ay, qy, out=buf[1])
        vx = np.subtract(bx, qx, out=buf[2])
        vy = np.subtract(by, qy, out=buf[3])
        left = np.multiply(ux, vy, out=buf[4])
        right = np.multiply(uy, vx, out=buf[5])
        det = np.subtract(left, right, out=buf[6])
        np.abs(left, out=left)
        np.abs(right, out=right)
        detsum = np.add(left, right, out=left)
        absdet = np.abs(det, out=buf[3])
        # undecided: |det| <= the error bound, or detsum not above _TINY (underflow), or (only when
        # the coordinates are huge) an overflow
        unsure = np.less_equal(absdet, np.multiply(detsum, CCW_ERRBOUND_A, out=right), out=bbuf[0])
        unsure |= np.less_equal(detsum, _TINY, out=bbuf[1])
        if huge:
            unsure |= ~np.isfinite(detsum)
    np.less(det, 0.0, out=neg)
    if (atol > 0).any():
        with np.errstate(over="ignore", invalid="ignore"):
            idx = np.nonzero(np.less_equal(absdet, atol * bound, out=bbuf[1]))
        if idx[0].size:
            pax, pay, pbx, pby, pcx, pcy = (np.broadcast_to(x, shape)[idx] for x in (ax, ay, bx, by, qx, qy))
            longest2 = np.maximum(np.maximum((pax - pcx) ** 2 + (pay - pcy) ** 2, (pbx - pcx) ** 2 + (pby - pcy) ** 2),
                                  (pax - pbx) ** 2 + (pay - pby) ** 2)
            a = np.broadcast_to(atol, shape)[idx]
            near[idx] = det[idx] ** 2 <= (a * a) * longest2
    idx = np.nonzero(unsure)
    if idx[0].size == 0:
        return None
    return idx, np.stack([np.broadcast_to(x, shape)[idx] for x in (ax, ay, bx, by, qx, qy)], axis=1)


def _exact_signs(six: np.ndarray) -> np.ndarray:
    """Exact signs of triangles given as rows (ax, ay, bx, by, cx, cy), each distinct row once
    (a stationary vertex on a wall repeats in every candidate pose). Rows are grouped by a hash
    of their bits, and every group checked equal to its first row (else the rows are sorted)."""
    bits = np.ascontiguousarray(six).view(np.uint64)
    with np.errstate(over="ignore"):
        mixed = (bits ^ (bits >> np.uint64(31))) * _HASH[None, :]
        h = (mixed ^ (mixed >> np.uint64(29))).sum(axis=1, dtype=np.uint64)
    _, first, inverse = np.unique(h, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    if not np.array_equal(bits, bits[first][inverse]):  # a collision: the slow, sure way
        rows, inverse = np.unique(six, axis=0, return_inverse=True)
        return orientation_signs(rows.reshape(-1, 3, 2))[:, 0][inverse.reshape(-1)]
    return orientation_signs(six[first].reshape(-1, 3, 2))[:, 0][inverse]


def _corner_near(cp: np.ndarray, atol: np.ndarray) -> np.ndarray:
    """(b,) some corner triple of each pose (b, 4, 2) within its ``atol`` of a wall: the float rule
    of :func:`service.core.geometry.orientation.near_walls` with the same operations, per pose."""
    i, j, k = (np.array(x) for x in zip(*_CORNER_TRIPLES))
    a, b, c = cp[:, i], cp[:, j], cp[:, k]
    det = np.abs((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))
    longest = np.maximum.reduce([np.hypot(*np.moveaxis(b - a, -1, 0)), np.hypot(*np.moveaxis(c - a, -1, 0)),
                                 np.hypot(*np.moveaxis(c - b, -1, 0))])
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.where(longest > 0, det / longest, 0.0)
    return (dist <= atol[:, None]).any(axis=1)


def batch_counts(points: np.ndarray, corners, tolerance: float, labels: np.ndarray, table: np.ndarray) -> BatchCounts:
    """:class:`BatchCounts` of poses ``points`` (C, N, 2) sharing the corner indices ``corners``;
    ``labels``/``table`` from :func:`service.core.mesh.distribution.zone_table` (n = 5)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2:
        raise InvalidInput(f"poses must be (C, N, 2); got {list(p.shape)}")
    n_poses, n = p.shape[:2]
    c = check_corners(corners, n)
    mask = np.ones(n, dtype=bool)
    mask[c] = False
    others = np.nonzero(mask)[0]
    k = labels.size
    ia = np.array([i for i, _ in CORNER_PAIRS])
    ib = np.array([j for _, j in CORNER_PAIRS])
    span = p.max(axis=1) - p.min(axis=1)
    diag = np.hypot(span[:, 0], span[:, 1])
    atol = tolerance * diag if tolerance > 0 else np.zeros(n_poses)
    bound = diag * (1 + 1e-9)
    cp = p[:, c]  # (C, 4, 2)
    corner_signs = orientation_signs(cp)  # (C, 4) exact
    corner_near = (corner_signs == 0).any(axis=1)
    if tolerance > 0:
        corner_near |= _corner_near(cp, atol)
    neg = np.empty((n_poses, 6, others.size), dtype=bool)
    near = np.zeros((n_poses, 6, others.size), dtype=bool)
    huge = bool(np.abs(p).max() > 2.0**500)  # only then can a product of differences overflow
    block = max(1, min(BLOCK, n_poses))
    buf = np.empty((7, block, 6, others.size))
    bbuf = np.empty((2, block, 6, others.size), dtype=bool)
    undecided = []
    for lo in range(0, n_poses, block):
        hi = min(lo + block, n_poses)
        b = hi - lo
        q = p[lo:hi, others]  # (b, N', 2)
        a, bb = cp[lo:hi, ia], cp[lo:hi, ib]  # (b, 6, 2)
        got = _vertex_signs(a[:, :, None, 0], a[:, :, None, 1], bb[:, :, None, 0], bb[:, :, None, 1],
                            q[:, None, :, 0], q[:, None, :, 1], atol[lo:hi, None, None], bound[lo:hi, None, None],
                            buf[:, :b], bbuf[:, :b], neg[lo:hi], near[lo:hi], huge)
        if got is not None:
            undecided.append(((got[0][0] + lo, got[0][1], got[0][2]), got[1]))
    if undecided:
        idx = tuple(np.concatenate([u[0][k] for u in undecided]) for k in range(3))
        exact = _exact_signs(np.concatenate([u[1] for u in undecided]))
        neg[idx] = exact < 0
        near[idx] |= exact == 0
    near_v = near.any(axis=1) | corner_near[:, None]  # (C, N')
    corner_code = ((corner_signs < 0).astype(np.int64) << np.arange(3, -1, -1, dtype=np.int64)).sum(axis=1)
    bits = (np.packbits(neg, axis=1)[:, 0] >> 2).astype(np.int64)  # the 6 signs, d_125 highest
    zone = table[(corner_code[:, None] << 6) | bits].astype(np.int64)
    if (zone[~near_v] < 0).any():
        raise InvalidInput("a vertex's sign vector is missing from the n=5 stratification")
    zone[near_v] = -1
    flat = zone + (np.arange(n_poses)[:, None] * k)
    counts = np.bincount(flat[zone >= 0], minlength=n_poses * k).reshape(n_poses, k).astype(np.int64)
    on_wall = near_v.sum(axis=1).astype(np.int64)
    return BatchCounts(counts, on_wall, corner_signs, corner_near)
