"""A stand-in for the MuJoCo episodes in tests of the dataset pipeline: poses built by geometry
(a grid laid flat, turned, folded along a line, crumpled), seeded, with the simulator's fields.

``run_episode(scenario, seed, params)`` returns a list of dicts with ``vertices``, ``faces``,
``corners``, ``rest_vertices``, ``settled``, ``frame``, ``scenario`` and ``episode`` (None); with
``params["frames"]`` = k it returns 3 frames (k, 2k, 3k steps). Episodes whose seed is divisible
by 7 are reported unsettled.
"""

from __future__ import annotations

import numpy as np


def grid(nx=37, ny=17, lx=0.6, ly=0.4, z=0.002):
    xs, ys = np.meshgrid(np.linspace(-lx / 2, lx / 2, nx), np.linspace(-ly / 2, ly / 2, ny))
    v = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)], axis=1)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    a = (j * nx + i).ravel()
    f = np.concatenate([np.stack([a, a + 1, a + nx + 1], 1), np.stack([a, a + nx + 1, a + nx], 1)])
    return v, f, np.array([0, nx - 1, nx * ny - 1, nx * (ny - 1)])


def fold(v, point, direction, lift=0.004):
    """Reflect the vertices left of the line (point, direction) onto the right, ``lift`` higher."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    n = np.array([-d[1], d[0]])
    s = (v[:, :2] - point) @ n
    out = v.copy()
    left = s > 0
    out[left, :2] -= 2 * s[left, None] * n
    out[left, 2] += lift
    return out


def pose(scenario, rng):
    v, f, c = grid()
    if scenario == "drop":
        pass
    elif scenario == "half-fold":
        v = fold(v, (rng.uniform(-0.05, 0.05), 0.0), (0.0, -1.0))
    elif scenario == "diagonal-fold":
        v = fold(v, (0.0, 0.0), (0.6, -0.4) if rng.random() < 0.5 else (0.6, 0.4))
    elif scenario == "corner-fold":
        t = rng.uniform(0.1, 0.45)
        corner = v[c[2], :2]
        v = fold(v, corner * (1 - t), (corner[1], -corner[0]))
    elif scenario == "flip":
        v[:, 1] = -v[:, 1]
    elif scenario == "crumple":
        v = v + rng.normal(0, [0.03, 0.03, 0.01], v.shape)
        v[:, 2] = np.abs(v[:, 2]) + 0.002
    else:
        raise ValueError(scenario)
    a = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    out = v.copy()
    out[:, :2] = v[:, :2] @ rot.T + rng.uniform(-0.05, 0.05, 2)
    return out, f, c


def run_episode(scenario, seed, params=None):
    rng = np.random.default_rng(seed)
    v, f, c = pose(scenario, rng)
    rest, _, _ = grid()
    k = (params or {}).get("frames")
    steps = [k, 2 * k, 3 * k] if k else [None]
    out = []
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        out.append({"vertices": v + (0 if last else 0.001 * (len(steps) - i)), "faces": f, "corners": c,
                    "rest_vertices": rest, "settled": last and seed % 7 != 0, "frame": step or 0,
                    "scenario": scenario, "episode": None})
    return out


def fake_dataset(path, store, episodes=24, size=32, seed=0):
    """A ``clothstrata simulate`` dataset of the stand-in episodes (every scenario)."""
    from service.label.simulate import SCENARIOS, simulate

    return simulate(list(SCENARIOS), episodes, str(path), seed=seed, size=size, workers=1, database_url=store,
                    runner="sim_fakes:run_episode", progress=False)
