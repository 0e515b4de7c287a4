"""A mesh of 200k vertices in process vs a lean float numpy version + table lookup (not a test).

  M   Service.mesh_distribution vs float numpy signs + the zone table, same run

Usage: python benchmarks/bench_mesh_large.py [--database-url PATH]
"""

from __future__ import annotations

import argparse

import numpy as np

from common import store_url, best  # noqa: E402 - first: puts the repository on sys.path

from service.core.geometry.signs import encode_many, triples  # noqa: E402
from service.ops import Service  # noqa: E402
from bench_exact import float_signs  # noqa: E402

def mesh_body(n: int = 200_000, seed: int = 0) -> tuple[np.ndarray, list[int]]:
    rng = np.random.default_rng(seed)
    side = int(np.sqrt(n))
    u, v = np.meshgrid(np.linspace(0, 0.6, side), np.linspace(0, 0.4, n // side + 1))
    xy = np.stack([u.ravel(), v.ravel()], 1)[:n]
    verts = np.column_stack([xy + rng.normal(scale=0.02, size=xy.shape), rng.normal(scale=0.01, size=n)])
    return verts, [0, side - 1, n - side, n - 1]


def bench_mesh(svc: Service, verts: np.ndarray, corners: list[int]) -> None:
    from service.core.mesh.distribution import zone_table

    atlas = svc.atlas(5)
    labels, table = zone_table(atlas.strat, "sn")
    t5 = np.asarray(triples(5))

    def naive():
        pts = verts[:, :2]
        others = np.setdiff1d(np.arange(len(pts)), corners)
        conf = np.concatenate([np.broadcast_to(pts[corners], (others.size, 4, 2)), pts[others, None, :]], axis=1)
        P = conf[:, t5]
        return table[encode_many(float_signs(P))]

    tn = best(naive)
    tm = best(lambda: svc.mesh_distribution(verts, corners, kind="sn"))
    print(f"\nM.  mesh of {len(verts):,} vertices, in process (best of 3)")
    print(f"    naive float numpy + table    {tn * 1e3:8.1f} ms")
    print(f"    Service.mesh_distribution    {tm * 1e3:8.1f} ms   {tm / tn:5.1f}x naive (goal <= 3x)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    args = ap.parse_args(argv)
    verts, corners = mesh_body()
    bench_mesh(Service.from_store(store_url(args.database_url)), verts, corners)


if __name__ == "__main__":
    main()
