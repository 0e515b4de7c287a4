"""Make the figures of the documentation with the project's own picture routes (in process).

    python docs/figures.py [--database-url data/clothstrata.sqlite]

writes docs/images/fold-zones.png: the zones of a cloth half folded (the right half lifted over
the left, 108 degrees), drawn on its flat layout, by ``Service.zones_picture`` (what
``POST /v1/pictures/zones`` answers).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from service.ops import Service

OUT = Path(__file__).resolve().parent / "images"


def fold(angle: float) -> tuple[np.ndarray, np.ndarray]:
    """(posed, flat) vertices of a 0.6 m x 0.4 m cloth (25 x 17 grid), its right half turned by ``angle``."""
    xs, ys = np.meshgrid(np.linspace(0, 0.6, 25), np.linspace(0, 0.4, 17))
    flat = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    v = flat.copy()
    right = flat[:, 0] > 0.3
    v[right, 0] = 0.3 + (flat[right, 0] - 0.3) * np.cos(angle)
    v[right, 2] = (flat[right, 0] - 0.3) * np.sin(angle)
    return v, flat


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


if __name__ == "__main__":
    main()
