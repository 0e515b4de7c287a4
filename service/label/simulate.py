"""``clothstrata simulate``: simulated cloth poses, what a camera above sees, and their exact labels.

Episode e (0-based) runs scenario ``scenarios[e % len(scenarios)]`` with its own seed, drawn
from (``seed``, e) by :class:`numpy.random.SeedSequence`; so a dataset is the same whatever the
number of workers or the order they finish in, and episode e of a longer run is episode e of a
shorter one. The simulator (:func:`service.sim.scenarios.run_episode`, the ``[sim]`` extra)
gives the settled pose of an episode, or (``frames`` = k) a pose every k steps and the last one.
Each pose is rendered (:mod:`service.sim.render`: depth, keypoints, visibility, the zone image)
and labelled by the code of ``clothstrata label`` (:func:`service.label.run.frame_rows`: the
same ``labels``, ``counts``, ``corner_signs``, ... and, with m = 5, the zones per vertex). Rows
go to Parquet in (episode, frame) order, in the encoding of :mod:`service.sim.dataset`.

A pose that did not settle within its budget keeps ``settled = false``: it is written (so the
run says what happened) but marked, and ``clothstrata learn`` leaves it out unless told.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from ..core.errors import InvalidInput
from ..io.meshes import MeshData
from .run import _service, frame_rows, run_units

__all__ = ["SCENARIOS", "RUNNER", "simulate", "simulate_unit", "episode_plan", "check_scenarios"]

#: the scenarios of the simulator, as ``--scenario`` names them
SCENARIOS = ("drop", "corner-fold", "half-fold", "diagonal-fold", "flip", "crumple")
#: the episode function: ``run_episode(scenario, seed, params) -> list of poses``
RUNNER = "service.sim.scenarios:run_episode"
_EPISODES_PER_UNIT = 2
_INSTALL = "pip install 'clothstrata[sim]'"


def check_scenarios(scenarios: Sequence[str] | str) -> list[str]:
    """The scenario names of a list or a comma-separated string, or InvalidInput naming the known ones."""
    names = [s.strip() for s in scenarios.split(",")] if isinstance(scenarios, str) else [str(s) for s in scenarios]
    names = [s for s in names if s]
    if not names:
        raise InvalidInput(f"give at least one scenario: {', '.join(SCENARIOS)}")
    bad = [s for s in names if s not in SCENARIOS]
    if bad:
        raise InvalidInput(f"unknown scenario {', '.join(map(repr, bad))}; the scenarios are {', '.join(SCENARIOS)}")
    return names


def episode_plan(scenarios: Sequence[str], episodes: int, seed: int) -> list[tuple[int, str, int]]:
    """(episode, scenario, episode seed) of every episode."""
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise InvalidInput(f"episodes must be an integer >= 1; got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInput(f"seed must be an integer >= 0; got {seed!r}")
    return [(e, scenarios[e % len(scenarios)], int(np.random.SeedSequence([int(seed), e]).generate_state(1)[0]))
            for e in range(int(episodes))]


def _runner(spec: str):
    module, _, name = spec.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except ImportError as exc:
        if module.startswith("service.sim"):
            raise InvalidInput(f"clothstrata simulate needs the MuJoCo simulator ({exc}); install it: {_INSTALL}") from None
        raise


def _field(pose, name):
    return pose[name] if isinstance(pose, dict) else getattr(pose, name)


def simulate_unit(database_url, runner: str, plan: Sequence[tuple[int, str, int]], size: int, kinds: Sequence[str],
                  frames: int | None, side: float, params: dict | None) -> list[dict]:
    """The rows of some episodes (what a worker runs)."""
    from ..core.mesh.distribution import DEFAULT_TOLERANCE
    from ..sim.render import CAMERA_HEIGHT, render, window

    svc = _service(database_url)
    run = _runner(runner)
    rows = []
    for episode, scenario, ep_seed in plan:
        p = dict(params or {})
        if frames:
            p["frames"] = int(frames)
        for i, pose in enumerate(run(scenario, ep_seed, p)):
            v = np.asarray(_field(pose, "vertices"), dtype=np.float64)
            f = np.asarray(_field(pose, "faces"), dtype=np.int64)
            c = np.asarray(_field(pose, "corners"), dtype=np.int64)
            rest = np.asarray(_field(pose, "rest_vertices"), dtype=np.float64)
            frame = int(_field(pose, "frame")) if _field(pose, "frame") is not None else i
            origin, _ = window(v, side)
            r = render(v, f, c, size, origin, side)
            labelled, d = frame_rows(svc, MeshData(v, f, c, rest), c, kinds, [5], DEFAULT_TOLERANCE, None, None, 0, frame)
            index = {name: k for k, name in enumerate(d["labels"])}
            zones = np.array([-1 if z is None else index[z] for z in d["zones"]], dtype=np.int64)
            row = labelled[0]
            got = pose.get("params") if isinstance(pose, dict) else getattr(pose, "params", None)
            pose_params = _steady(p if got is None else got)  # what the simulator drew, when it says
            rows.append({
                "episode": episode, "scenario": scenario, "frame": frame, "settled": bool(_field(pose, "settled")),
                "vertices": v, "faces": f.astype(np.int32), "corners": c, "rest_vertices": rest, "depth": r.depth,
                "keypoints": r.keypoints, "visible": r.visible, "zones": r.zone_image(zones), "kind": row["kind"],
                "labels": row["labels"], "counts": np.asarray(row["counts"], dtype=np.int64), "m": row["m"],
                "corner_signs": row["corner_signs"], "on_wall": row["on_wall"], "binned": row["binned"],
                "method": row["method"], "seed": ep_seed, "params": json.dumps(pose_params, sort_keys=True, default=_jsonable),
                "origin": np.asarray(r.origin), "pixel": r.pixel, "camera_height": CAMERA_HEIGHT,
            })
            for more in labelled[1:]:
                rows[-1][f"labels_{more['kind']}"] = more["labels"]
                rows[-1][f"counts_{more['kind']}"] = np.asarray(more["counts"], dtype=np.int64)
    return rows


#: keys of the simulator's parameters that differ from run to run (timings): not written
_VOLATILE = ("wall_seconds",)


def _steady(params):
    """``params`` without the run-dependent timings, so that a seed gives the same dataset."""
    if isinstance(params, dict):
        return {k: _steady(v) for k, v in params.items() if k not in _VOLATILE}
    if isinstance(params, (list, tuple)):
        return [_steady(v) for v in params]
    return params


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"{type(x).__name__} is not JSON")


def simulate(
    scenarios: Sequence[str] | str,
    episodes: int,
    out: str,
    *,
    seed: int = 0,
    size: int = 64,
    frames: int | None = None,
    kinds: Sequence[str] | str = ("sn", "sigma"),
    side: float | None = None,
    params: dict | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    database_url=None,
    runner: str | None = None,
    progress: bool = True,
) -> dict:
    """Simulate, render and label ``episodes`` episodes into the Parquet file ``out``.

    ``scheduler`` and ``workers`` as for ``clothstrata label`` (:func:`service.label.run.run_units`).
    ``runner`` is ``"module:function"``, the episode function (default :data:`RUNNER`).
    ``kinds``: the first gives ``kind``, ``labels``, ``counts`` and the zone image; each other
    kind K adds ``labels_K`` and ``counts_K``. Returns the counts of rows, episodes and unsettled poses.
    """
    import pyarrow.parquet as pq
    from tqdm import tqdm

    from ..sim.dataset import table
    from ..sim.render import MAX_SIZE, SIDE
    from ..store.paths import resolve_url

    names = check_scenarios(scenarios)
    plan = episode_plan(names, episodes, seed)
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 1 <= size <= MAX_SIZE:
        raise InvalidInput(f"size must be an integer number of pixels in 1..{MAX_SIZE}; got {size!r}")
    if frames is not None and (isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1):
        raise InvalidInput(f"frames must be an integer >= 1 (a pose every so many steps); got {frames!r}")
    runner = runner or RUNNER
    _runner(runner)  # fail early (and clearly) without the simulator
    url = str(resolve_url(database_url))
    svc = _service(url)  # and without the store
    kinds = [kinds] if isinstance(kinds, str) else list(dict.fromkeys(kinds))
    if not kinds:
        raise InvalidInput("give at least one state kind")
    for kind in kinds:  # known kinds
        svc.mesh_distribution(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.4]]), [0, 1, 2, 3], kind=kind)
    units = [plan[i:i + _EPISODES_PER_UNIT] for i in range(0, len(plan), _EPISODES_PER_UNIT)]
    args = (int(size), kinds, frames, float(side or SIDE), params)
    out_path = Path(out)
    tmp = out_path.with_name(out_path.name + ".tmp")
    bar = tqdm(total=len(plan), unit="episode", desc="simulate", disable=not progress)
    pending: dict[int, list[dict]] = {}
    state = {"next": 0, "rows": 0, "unsettled": 0}
    writer = pq.ParquetWriter(tmp, table([], kinds[1:]).schema)

    def done(i: int, rows: list[dict]) -> None:
        pending[i] = rows
        bar.update(len(units[i]))
        while state["next"] in pending:  # write units in order, as soon as they are contiguous
            got = pending.pop(state["next"])
            if got:
                writer.write_table(table(got, kinds[1:]))
            state["rows"] += len(got)
            state["unsettled"] += sum(not r["settled"] for r in got)
            state["next"] += 1

    try:
        run_units(simulate_unit, [(url, runner, u, *args) for u in units], workers, scheduler, done)
    except BaseException:
        writer.close()
        tmp.unlink(missing_ok=True)
        raise
    finally:
        bar.close()
    writer.close()
    os.replace(tmp, out_path)
    return {"rows": state["rows"], "episodes": len(plan), "unsettled": state["unsettled"], "out": str(out_path)}
