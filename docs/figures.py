"""Make the figures of the documentation with the project's own picture routes (in process).

    python docs/figures.py [--database-url data/clothstrata.sqlite]

writes docs/images/fold-zones.png: the zones of a cloth half folded (the right half lifted over
the left, 108 degrees), drawn on its flat layout, by ``Service.zones_picture`` (what
``POST /v1/pictures/zones`` answers); and docs/images/mesh-plan.png: a plan from the flat
example cloth to the distribution of its simulated corner fold, by ``Service.mesh_plan_picture``
(``POST /v1/pictures/mesh-plan``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from service.ops import Service

OUT = Path(__file__).resolve().parent / "images"
MESHES = Path(__file__).resolve().parents[1] / "examples" / "meshes"


def fold(angle: float) -> tuple[np.ndarray, np.ndarray]:
    """(posed, flat) vertices of a 0.6 m x 0.4 m cloth (25 x 17 grid), its right half turned by ``angle``."""
    xs, ys = np.meshgrid(np.linspace(0, 0.6, 25), np.linspace(0, 0.4, 17))
    flat = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    v = flat.copy()
    right = flat[:, 0] > 0.3
    v[right, 0] = 0.3 + (flat[right, 0] - 0.3) * np.cos(angle)
    v[right, 2] = (flat[right, 0] - 0.3) * np.sin(angle)
    return v, flat


def mesh_plan(svc) -> bytes:
    """The plan from examples/meshes/flat.npz to corner_fold_2.npz's sigma distribution, 2 steps."""
    real = svc.mesh_distribution(str(MESHES / "corner_fold_2.npz"), None, kind="sigma")
    counts = {label: n for label, n in zip(real["labels"], real["counts"]) if n}
    return svc.mesh_plan_picture(str(MESHES / "flat.npz"), None, target={"counts": counts}, kind="sigma", max_steps=2,
                                 fmt="png", title="from the flat cloth to a simulated corner fold's distribution (sigma)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default="data/clothstrata.sqlite")
    args = ap.parse_args()
    svc = Service.from_store(args.database_url)
    posed, flat = fold(0.6 * np.pi)
    png = svc.zones_picture(posed, [0, 24, 424, 400], kind="sigma", fmt="png", rest_vertices=flat,
                            title="a cloth half folded: zones of its vertices (kind sigma)")
    OUT.mkdir(exist_ok=True)
    (OUT / "fold-zones.png").write_bytes(png)
    print(f"wrote {OUT / 'fold-zones.png'} ({len(png)} bytes)")
    png = mesh_plan(svc)
    (OUT / "mesh-plan.png").write_bytes(png)
    print(f"wrote {OUT / 'mesh-plan.png'} ({len(png)} bytes)")


if __name__ == "__main__":
    main()
