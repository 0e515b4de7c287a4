"""model mujoco through the real simulator (the [sim] extra, which the test extra installs): a
corner fold of a small cloth, the ideal model against it, and a plan to the simulated distribution."""

from __future__ import annotations

import numpy as np

from cloth_grid import grid_cloth

# a 0.36 m x 0.24 m cloth of 13 x 9 vertices: the simulator settles it in seconds
V, F, C = grid_cloth(nx=13, ny=9, w=0.36, h=0.24, z=0.0)
P1, P3 = V[C[0], :2], V[C[2], :2]
TO = (P1 + 0.4 * (P3 - P1)).tolist()
FOLD = {"type": "corner-fold", "corner": 1, "to": TO}
BODY = {"vertices": V.tolist(), "faces": F.tolist(), "corners": C, "kind": "sigma"}


def test_mujoco_corner_fold_and_a_plan_to_its_distribution(client):
    r = client.post("/v1/mesh/apply", json={**BODY, "primitive": FOLD, "model": "mujoco"})
    assert r.status_code == 200, r.text
    sim = r.json()
    details = sim["details"]
    assert details["model"] == "mujoco" and details["approximate"] is True and details["settled"] is True
    assert details["simulator"]["mujoco"] and details["simulator"]["params"]
    v = np.array(sim["vertices"])
    # the corner was carried most of the way to where it was asked (a real cloth slides a little)
    assert np.linalg.norm(v[C[0], :2] - TO) < 0.25 * np.linalg.norm(P1 - TO)
    ideal = client.post("/v1/mesh/apply", json={**BODY, "primitive": FOLD}).json()
    sim_counts, ideal_counts = np.array(sim["distribution"]["counts"]), np.array(ideal["distribution"]["counts"])
    flat_counts = np.array(ideal["before"])
    # the ideal model predicts the simulated fold better than "nothing changes" does
    assert np.linalg.norm(ideal_counts - sim_counts) < np.linalg.norm(flat_counts - sim_counts)
    # a plan to the simulated distribution finds one corner fold at least as close as the ideal one
    target = {lab: int(n) for lab, n in zip(sim["distribution"]["labels"], sim_counts) if n}
    plan = client.post("/v1/mesh/plans", json={**BODY, "target": {"counts": target}, "max_steps": 1,
                                               "primitives": ["corner-fold"]}).json()
    assert [s["primitive"]["type"] for s in plan["steps"]] == ["corner-fold"]
    assert plan["distance"] <= np.linalg.norm(ideal_counts - sim_counts)
