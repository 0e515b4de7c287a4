"""Mesh primitives and plans between distributions, timed side by side with baselines.

    python benchmarks/bench_primitives.py [--repeat 20] [--no-mujoco]

1. One ideal primitive (corner p1 laid 40 % along the diagonal) on the 629-vertex cloth, in
   process: the core model alone, and ``Service.apply_primitive`` whole (both distributions,
   the changes), against the baseline a user of the distribution API would write: the same
   reflection in numpy with a float side test, and two ``mesh_distribution`` calls.
2. A 2-step plan (beam 2, every primitive type) to each of the three kinds of target (counts, a
   mesh, a named goal), with the batch kernel against the same search scoring each candidate
   pose one at a time through the one-pose path (``vertex_signs`` + ``bin_zones``); both must
   find plans at the same distance.
3. The ideal primitives against simulated poses (examples/meshes, and ../shared/meshes when it
   is there): corner folds at 20 % and 40 % of the diagonal, the half and diagonal folds, as
   distances between count vectors.
4. With the ``[sim]`` extra: one ``mujoco`` corner fold of the same cloth, against the ideal one
   and ../shared/meshes.

Times are medians of wall-clock seconds, with the process's CPU seconds beside them (on a
shared machine the wall clock also counts other people's work).
"""

from __future__ import annotations

import argparse
import statistics
import time

import common  # noqa: F401  (the repository on sys.path)
import numpy as np

from service.core.mesh.distribution import absolute_tolerance, bin_zones, vertex_signs, zone_table
from service.core.mesh.planning import distances_to, search
from service.core.mesh.primitives import apply_ideal, parse_primitive
from service.ops import Service
from service.store.build import compute_stratifications

SHARED = common.ROOT.parent / "shared" / "meshes"
EXAMPLES = common.ROOT / "examples" / "meshes"


def grid_cloth(nx=37, ny=17, w=0.6, h=0.4, z=0.003):
    xs, ys = np.linspace(-w / 2, w / 2, nx), np.linspace(-h / 2, h / 2, ny)
    v = np.array([[x, y, z] for x in xs for y in ys])
    faces = [[i * ny + j, (i + 1) * ny + j, i * ny + j + 1] for i in range(nx - 1) for j in range(ny - 1)]
    faces += [[(i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1] for i in range(nx - 1) for j in range(ny - 1)]
    return v, np.array(faces), [0, (nx - 1) * ny, nx * ny - 1, ny - 1]


def timed(fn, repeat: int):
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--plan-repeat", type=int, default=3)
    ap.add_argument("--no-mujoco", action="store_true")
    args = ap.parse_args()
    strats, _ = compute_stratifications(5, "exact")
    svc = Service(strats)
    if (SHARED / "flat.npz").exists():
        flat = np.load(SHARED / "flat.npz")
        V, F, C = flat["vertices"], flat["faces"], flat["corners"].tolist()
        where = str(SHARED / "flat.npz")
    else:
        V, F, C = grid_cloth()
        where = "a generated 37 x 17 grid"
    kind = "sigma"
    labels, table = zone_table(strats[5], kind)
    p1, p3 = V[C[0], :2], V[C[2], :2]
    to = (p1 + 0.4 * (p3 - p1)).tolist()
    prim = {"type": "corner-fold", "corner": 1, "to": to}
    print(f"mesh: {where}, {V.shape[0]} vertices; kind {kind}, m = 5; primitive {prim}")

    # 1. one ideal primitive
    local = V.astype(np.float64)
    core_w, core_c, _ = timed(lambda: apply_ideal(local, parse_primitive(prim), C, 0.003), args.repeat)
    whole_w, whole_c, answer = timed(lambda: svc.apply_primitive(V, C, prim, kind=kind, faces=F), args.repeat)

    def baseline():
        before = svc.mesh_distribution(V, C, kind=kind)
        xy = V[:, :2]
        start = xy[C[0]]
        mid, d = (start + to) / 2, np.array([-(to[1] - start[1]), to[0] - start[0]])
        side = d[0] * (xy[:, 1] - mid[1]) - d[1] * (xy[:, 0] - mid[0]) > 0  # float side test
        n = d / np.hypot(*d)
        new = V.copy()
        r = xy[side] - mid
        new[side, :2] = xy[side] - 2 * np.outer(r @ np.array([n[1], -n[0]]), [n[1], -n[0]])
        new[side, 2] += 0.003
        after = svc.mesh_distribution(new, C, kind=kind)
        return float(np.linalg.norm(np.subtract(after["counts"], before["counts"])))

    base_w, base_c, base_d = timed(baseline, args.repeat)
    print("\n1. one ideal primitive, in process (target <= 20 ms)")
    print(f"   core apply_ideal              {core_w * 1e3:7.2f} ms wall  {core_c * 1e3:7.2f} ms cpu")
    print(f"   Service.apply_primitive       {whole_w * 1e3:7.2f} ms wall  {whole_c * 1e3:7.2f} ms cpu")
    print(f"   baseline (numpy + 2 x mesh_distribution) {base_w * 1e3:7.2f} ms wall  {base_c * 1e3:7.2f} ms cpu")
    print(f"   apply / baseline: {whole_w / base_w:.2f}x wall, {whole_c / base_c:.2f}x cpu; "
          f"distance {answer['distance']:.3f} (baseline {base_d:.3f})")

    # 2. 2-step plans to the three kinds of target
    ideal_counts = np.array(answer["distribution"]["counts"])
    if (SHARED / "corner_fold_2.npz").exists():
        real = svc.mesh_distribution(str(SHARED / "corner_fold_2.npz"), None, kind=kind)
        counts_target, counts_name = np.array(real["counts"]), "corner_fold_2.npz's counts"
        mesh_target = np.load(SHARED / "half_fold.npz")["vertices"]
        mesh_name = "half_fold.npz"
    else:
        counts_target, counts_name = ideal_counts, "the ideal corner fold's counts"
        mesh_target = np.array(svc.apply_primitive(V, C, {"type": "fold", "line": [[0.1, 0.2], [0.15, -0.2]]}, kind=kind)["vertices"])
        mesh_name = "an ideal fold's pose"
    targets = [
        (counts_name, {"counts": {lab: int(n) for lab, n in zip(answer["distribution"]["labels"], counts_target) if n}}),
        (mesh_name, {"vertices": mesh_target}),
        ("goal half-fold", {"goal": "half-fold"}),
    ]
    print("\n2. 2-step plans, beam 2, fold + corner-fold + flip (target <= 2 s, >= 500 candidates per step)")
    xy = V[:, :2].astype(np.float64)
    start = svc.mesh_distribution(V, C, kind=kind)
    for name, target in targets:
        w, c, plan = timed(lambda: svc.plan_mesh(V, C, target, kind=kind, max_steps=2), args.plan_repeat)
        # the baseline: the same search, every candidate scored by the one-pose path
        target_rows = (np.array([[plan["target"]["counts"][i] for i in range(len(labels))]])
                       if "counts" in plan["target"] else None)
        if target_rows is None:  # a degenerate goal: the alternatives, as the service built them
            from service.core.mesh.batch import batch_counts
            from service.core.mesh.planning import goal_poses

            _, _, noisy = goal_poses(xy, C, target["goal"], 1e-3 * float(np.hypot(*np.ptp(xy, axis=0))), 64, 0)
            bc = batch_counts(noisy, C, 1e-5, labels, table)
            target_rows = np.unique(bc.counts[~bc.corner_near], axis=0)

        def one_by_one(poses, rows=target_rows):
            counts = np.stack([bin_zones(vertex_signs(p, C, absolute_tolerance(p, 1e-5)), p.shape[0], labels, table).counts
                               for p in poses])
            return counts, distances_to(counts, rows)

        d0 = float(distances_to(np.array(start["counts"])[None], target_rows)[0])
        bw, bc_, base = timed(lambda: search(xy, C, one_by_one, d0, ("fold", "corner-fold", "flip"), 2, 2), 1)
        same = abs(base.distances[-1] - plan["distance"]) < 1e-9 if base.distances else plan["distance"] == d0
        print(f"   to {name:32s} {w:6.2f} s wall {c:6.2f} s cpu; {plan['search']['candidates_per_step']} poses per step, "
              f"distance {plan['start_distance']:.1f} -> {plan['distance']:.1f} in {len(plan['steps'])} steps")
        print(f"      baseline, one pose at a time:  {bw:6.2f} s wall {bc_:6.2f} s cpu; batch / baseline {w / bw:.2f}x wall, "
              f"{c / bc_:.2f}x cpu; same distance: {same}")

    # 3. the ideal model against simulated poses: the repository's own, and those beside it
    for folder in (EXAMPLES, SHARED):
        if not (folder / "corner_fold_2.npz").exists():
            continue
        print(f"\n3. ideal primitives against {folder.relative_to(common.ROOT.parent)} (MuJoCo poses): "
              "distances between count vectors")
        flat_path = str(folder / "flat.npz")
        fv = np.load(flat_path)
        fc = fv["corners"].tolist()
        q1, q2, q3 = (fv["vertices"][fc[k], :2] for k in (0, 1, 2))
        cases = [("corner_fold_1", {"type": "corner-fold", "corner": 1, "to": (q1 + 0.2 * (q3 - q1)).tolist()}),
                 ("corner_fold_2", {"type": "corner-fold", "corner": 1, "to": (q1 + 0.4 * (q3 - q1)).tolist()}),
                 ("half_fold", {"type": "corner-fold", "corner": 1, "to": q2.tolist()}),
                 ("diagonal_fold", {"type": "fold", "line": [q2.tolist(), fv["vertices"][fc[3], :2].tolist()]})]
        for k in ("sn", "sigma"):
            for name, pr in cases:
                if not (folder / f"{name}.npz").exists():
                    continue
                real = np.array(svc.mesh_distribution(str(folder / f"{name}.npz"), None, kind=k)["counts"])
                ideal = svc.apply_primitive(flat_path, None, pr, kind=k)
                flat_d = float(np.linalg.norm(np.array(ideal["before"]) - real))
                line = f"   {k:5s} {name:14s} flat - real {flat_d:6.1f}"
                if ideal["nearby"] is None:
                    d = float(np.linalg.norm(np.array(ideal["distribution"]["counts"]) - real))
                    line += f"   ideal - real {d:6.1f}   ({d / flat_d:.0%} of flat - real)"
                else:  # degenerate: the outcomes just off the point
                    outs = ideal["nearby"]["outcomes"]
                    ds = [float(np.linalg.norm(np.array(o["counts"]) - real)) for o in outs]
                    best = int(np.argmin(ds))
                    line += (f"   degenerate ({', '.join(ideal['degenerate'])}); nearest outcome under noise "
                             f"{outs[best]['corner_signs']} (p = {outs[best]['p']:.2f}) - real {ds[best]:6.1f}, "
                             f"the noise's mean - real {np.linalg.norm(np.array(ideal['nearby']['counts']) - real):6.1f}")
                print(line)

    # 4. mujoco
    if args.no_mujoco:
        return
    import service.sim as sim

    if not sim.available():
        print("\n4. mujoco: the [sim] extra is not installed (pip install 'clothstrata[sim]')")
        return
    w, c, simmed = timed(lambda: svc.apply_primitive(V, C, prim, model="mujoco", kind=kind, faces=F), 1)
    sim_counts = np.array(simmed["distribution"]["counts"])
    print(f"\n4. one mujoco corner fold of {V.shape[0]} vertices (target <= 30 s): {w:.1f} s wall {c:.1f} s cpu, "
          f"settled {simmed['details']['settled']}, MuJoCo {simmed['details']['simulator'].get('mujoco')}")
    print(f"   distance between count vectors ({kind}): ideal - mujoco {np.linalg.norm(ideal_counts - sim_counts):.1f}, "
          f"flat - ideal {answer['distance']:.1f}, flat - mujoco {simmed['distance']:.1f}")
    if (SHARED / "corner_fold_2.npz").exists():
        real = np.array(svc.mesh_distribution(str(SHARED / "corner_fold_2.npz"), None, kind=kind)["counts"])
        print(f"   against corner_fold_2.npz: ideal {np.linalg.norm(ideal_counts - real):.1f}, "
              f"mujoco (this run) {np.linalg.norm(sim_counts - real):.1f}")


if __name__ == "__main__":
    main()
