"""Depth rendering side by side, in one run (ratios are the figures; the machine is shared).

``service.sim.render.render`` (the whole call: depth, top face and vertex, keypoints, visibility)
against two baselines computing the same depth image:

- ``loop``: the textbook z-buffer, one triangle at a time (numpy over its bounding box);
- ``dense``: every pixel against every triangle at once (numpy, in blocks of pixels).

Each baseline's image is checked equal to ours first. Goal: <= 5 ms a 64 x 64 pose of a
629-vertex mesh. Poses: the example meshes of examples/meshes when they are there, else a flat and a
folded grid of the same size. Wall and CPU time are both printed: on a shared machine the wall
time includes waiting for a core.

    python benchmarks/bench_render.py [--size 64] [--repeat 50]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import ROOT  # noqa: F401 - puts the repository on sys.path

from service.sim.render import CAMERA_HEIGHT, render, window  # noqa: E402

MESHES = ROOT / "examples" / "meshes"


def grid(nx: int = 37, ny: int = 17, lx: float = 0.6, ly: float = 0.4, z: float = 0.003):
    xs, ys = np.meshgrid(np.linspace(-lx / 2, lx / 2, nx), np.linspace(-ly / 2, ly / 2, ny))
    v = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)], axis=1)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    a = (j * nx + i).ravel()
    f = np.concatenate([np.stack([a, a + 1, a + nx + 1], 1), np.stack([a, a + nx + 1, a + nx], 1)])
    return v, f, np.array([0, nx - 1, nx * ny - 1, nx * (ny - 1)])


def poses():
    if MESHES.is_dir():
        for p in sorted(MESHES.glob("*.npz")):
            with np.load(p) as d:
                yield p.stem, d["vertices"], d["faces"], d["corners"]
        return
    v, f, c = grid()
    yield "flat grid", v, f, c
    folded = v.copy()
    right = folded[:, 0] > 0
    folded[right, 0] = -folded[right, 0]
    folded[right, 2] = 0.01 + 0.003
    yield "folded grid", folded, f, c


def _pixels(vertices, size, origin, side):
    x0, y0 = origin
    pix = side / size
    return (vertices[:, 0] - x0) / pix - 0.5, (y0 + side - vertices[:, 1]) / pix - 0.5, vertices[:, 2]


def loop_depth(vertices, faces, size, origin, side):
    """The textbook z-buffer: one triangle at a time over its pixel bounding box."""
    px, py, h = _pixels(vertices, size, origin, side)
    zbuf = np.full((size, size), -np.inf)
    for a, b, c in faces:
        xs, ys = px[[a, b, c]], py[[a, b, c]]
        c0, c1 = max(int(np.ceil(xs.min())), 0), min(int(np.floor(xs.max())), size - 1)
        r0, r1 = max(int(np.ceil(ys.min())), 0), min(int(np.floor(ys.max())), size - 1)
        if c1 < c0 or r1 < r0:
            continue
        den = (ys[1] - ys[2]) * (xs[0] - xs[2]) + (xs[2] - xs[1]) * (ys[0] - ys[2])
        if den == 0:
            continue
        X, Y = np.meshgrid(np.arange(c0, c1 + 1), np.arange(r0, r1 + 1))
        l0 = ((ys[1] - ys[2]) * (X - xs[2]) + (xs[2] - xs[1]) * (Y - ys[2])) / den
        l1 = ((ys[2] - ys[0]) * (X - xs[2]) + (xs[0] - xs[2]) * (Y - ys[2])) / den
        l2 = 1 - l0 - l1
        inside = (l0 >= -1e-12) & (l1 >= -1e-12) & (l2 >= -1e-12)
        z = l0 * h[a] + l1 * h[b] + l2 * h[c]
        sub = zbuf[r0:r1 + 1, c0:c1 + 1]
        np.copyto(sub, np.maximum(sub, np.where(inside, z, -np.inf)))
    zbuf[zbuf < 0] = -np.inf  # below the table: the table
    return np.where(np.isfinite(zbuf), CAMERA_HEIGHT - zbuf, CAMERA_HEIGHT).astype(np.float32)


def dense_depth(vertices, faces, size, origin, side, block: int = 512):
    """Every pixel against every triangle (numpy, ``block`` pixels at a time)."""
    px, py, h = _pixels(vertices, size, origin, side)
    tx, ty, th = px[faces], py[faces], h[faces]
    den = (ty[:, 1] - ty[:, 2]) * (tx[:, 0] - tx[:, 2]) + (tx[:, 2] - tx[:, 1]) * (ty[:, 0] - ty[:, 2])
    keep = den != 0
    tx, ty, th, den = tx[keep], ty[keep], th[keep], den[keep]
    rr, cc = np.divmod(np.arange(size * size), size)
    out = np.full(size * size, -np.inf)
    for lo in range(0, size * size, block):
        X, Y = cc[lo:lo + block, None].astype(float), rr[lo:lo + block, None].astype(float)
        l0 = ((ty[:, 1] - ty[:, 2]) * (X - tx[:, 2]) + (tx[:, 2] - tx[:, 1]) * (Y - ty[:, 2])) / den
        l1 = ((ty[:, 2] - ty[:, 0]) * (X - tx[:, 2]) + (tx[:, 0] - tx[:, 2]) * (Y - ty[:, 2])) / den
        l2 = 1 - l0 - l1
        z = l0 * th[:, 0] + l1 * th[:, 1] + l2 * th[:, 2]
        z = np.where((l0 >= -1e-12) & (l1 >= -1e-12) & (l2 >= -1e-12), z, -np.inf)
        out[lo:lo + block] = z.max(axis=1)
    out[out < 0] = -np.inf
    return np.where(np.isfinite(out), CAMERA_HEIGHT - out, CAMERA_HEIGHT).astype(np.float32).reshape(size, size)


def per_call(fn, repeat: int) -> tuple[float, float]:
    """Median (wall, CPU) seconds of one call over ``repeat`` calls (after one warm-up). On a
    shared machine the wall time includes waiting for a core; the CPU time does not."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - t)
    return float(np.median(wall)), float(np.median(cpu))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    size = args.size
    print(f"{size} x {size} pixels; median wall ms (CPU ms) per pose")
    print(f"{'pose':<16} {'ours':>13} {'loop':>15} {'dense':>15} {'loop/ours':>10} {'dense/ours':>11}")
    worst, worst_cpu = 0.0, 0.0
    for name, v, f, c in poses():
        origin, side = window(v)
        r = render(v, f, c, size, origin, side)
        for base in (loop_depth, dense_depth):
            ref = base(v, f, size, origin, side)
            if not np.allclose(ref, r.depth, atol=1e-6):
                raise SystemExit(f"{name}: {base.__name__} differs from render at {int((abs(ref - r.depth) > 1e-6).sum())} pixels")
        ours = per_call(lambda: render(v, f, c, size), args.repeat)
        loop = per_call(lambda: loop_depth(v, f, size, origin, side), max(3, args.repeat // 10))
        dense = per_call(lambda: dense_depth(v, f, size, origin, side), max(3, args.repeat // 10))
        worst, worst_cpu = max(worst, ours[0]), max(worst_cpu, ours[1])
        ms = lambda w: f"{w[0] * 1e3:.2f} ({w[1] * 1e3:.2f})"  # noqa: E731
        print(f"{name:<16} {ms(ours):>13} {ms(loop):>15} {ms(dense):>15} {loop[0] / ours[0]:10.1f} {dense[0] / ours[0]:11.1f}")
    print(f"slowest pose: {worst * 1e3:.2f} ms wall, {worst_cpu * 1e3:.2f} ms CPU (goal <= 5 ms): "
          f"{'met' if worst <= 5e-3 else 'met in CPU time' if worst_cpu <= 5e-3 else 'NOT met'}")


if __name__ == "__main__":
    main()
