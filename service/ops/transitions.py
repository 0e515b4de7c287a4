"""Shortest wall-crossing sequences between strata or to states."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..core.errors import (
    InvalidInput,
)
from ..core.graph.atlas import Atlas, NotAStratum, Path, alignment
from ..core.graph.bounds import excess_table
from ..core.graph.orbitgraph import PairBound, RestrictionBound
from ..core.strata.model import Transported
from .base import NotStored, ServiceBase

__all__ = ["TransitionOps"]


class TransitionOps(ServiceBase):
    def _endpoint(self, spec: Mapping, role: str) -> tuple[Atlas, int]:
        if "signs" in spec and spec["signs"] is not None:
            return self.lookup(spec["signs"])
        if "points" in spec and spec["points"] is not None:
            c = self.classify(
                spec["points"], 0.0, spec.get("normal"), up=spec.get("up"), row_format=spec.get("row_format")
            )
            if c["stratum"] is None:
                if c["occluded"]:
                    hidden = ", ".join(f"p{i}" for i in c["occluded"])
                    raise InvalidInput(f"the {role} configuration has occluded points ({hidden}): a transition needs every point")
                if c["degenerate"]:
                    walls = ", ".join("".join(map(str, t)) for t in c["degenerate"])
                    raise InvalidInput(f"the {role} configuration lies on a wall (collinear: {walls})")
                raise NotStored(f"the {role} configuration has n={c['n']}: {c['note']}")
            return self.lookup(c["signs"])
        raise InvalidInput(f"the {role} needs 'signs' or 'points'")

    def shortest(
        self,
        source: Mapping,
        target: Mapping,
        over: str = "strata",
        movable: Sequence[int] | None = None,
        avoid: Sequence[str] | None = None,
        avoid_states: Sequence[Mapping] | None = None,
    ) -> dict:
        """A shortest sequence of wall crossings (see the API docs for the shapes)."""
        orbit = self._orbit_endpoints(source, target)
        if orbit is not None:
            if over != "strata" or movable is not None or avoid or avoid_states:
                raise InvalidInput(f"n={orbit[0].n} is held by its S_n orbits: only a shortest transition between two "
                                   "strata is served (no 'over', 'movable', 'avoid' or 'avoid_states')")
            return self._orbit_shortest(source, *orbit)
        atlas, src = self._endpoint(source, "source")
        n = atlas.n
        mov = None
        if movable is not None:
            bad = [p for p in movable if not 1 <= p <= n]
            if bad or not movable:
                raise InvalidInput(f"movable points are labels 1..{n}; got {list(movable)}")
            mov = sorted({p - 1 for p in movable})
        if over != "strata" and over not in atlas.strat.states:
            raise InvalidInput(f"'over' is 'strata' or a state kind of n={n}: {', '.join(atlas.strat.states)}")
        kind = over if over != "strata" else None
        tgt_state = None
        if "state" in target and target["state"] is not None:
            tkind = target.get("kind") or kind or "sn"
            if kind is not None and tkind != kind:
                raise InvalidInput(f"the target state is of kind {tkind!r} but the search is over {kind!r}")
            if tkind not in atlas.strat.states:
                raise InvalidInput(f"unknown state kind {tkind!r} for n={n}; kinds: {', '.join(atlas.strat.states)}")
            tgt_state = (tkind, self._code_for(target["state"], n, "the target state"))
            targets = atlas.members(tkind, tgt_state[1])
            tcodes = atlas.member_codes(tkind, tgt_state[1])
        else:
            tatlas, tgt = self._endpoint(target, "target")
            if tatlas.n != n:
                raise InvalidInput(f"source and target have different n ({n} and {tatlas.n})")
            targets, tcodes = np.asarray([tgt]), None
        avoid_idx = self._avoided(atlas, kind, avoid or [], avoid_states or [])
        opts = dict(movable=mov, avoid=avoid_idx)
        if kind is None:
            path = atlas.shortest_path(src, targets, codes=tcodes, **opts)
            body = self._strata_path(atlas, path, mov)
        else:
            of = atlas.state_of(kind)
            t = of[targets[0]] if tgt_state is None else atlas.state_index(kind, tgt_state[1])
            path = atlas.shortest_state_path(kind, int(of[src]), int(t), **opts)
            body = self._state_path(atlas, kind, path, mov)
        return {
            "n": n,
            "over": over,
            "source": body["path"][0]["signs"],
            "target": body["path"][-1]["signs"],
            "target_state": {"kind": tgt_state[0], "label": self._signs(tgt_state[1], n)} if tgt_state else None,
            "length": path.length,
            **body,
            "plan": self._plan_link(source, body, kind, tgt_state, movable, n),
        }

    def _orbit_endpoints(self, source: Mapping, target: Mapping):
        """(graph, source code, target code) when both ends are strata of an n held by its
        orbits (given by signs, or by points classified exactly), else None."""
        if not self.orbit_graphs:
            return None
        ends = []
        for spec, role in ((source, "source"), (target, "target")):
            if spec.get("signs") is not None:
                signs = spec["signs"]
            elif spec.get("points") is not None:
                c = self.classify(spec["points"], 0.0, spec.get("normal"), up=spec.get("up"), row_format=spec.get("row_format"))
                if c["n"] not in self.orbit_graphs:
                    return None
                if c["stratum"] is None:
                    raise InvalidInput(f"the {role} configuration lies on a wall or has occluded points")
                signs = c["signs"]
            else:
                return None
            found = self._orbit_lookup(signs)
            if found is None:
                return None
            ends.append(found)
        (g, a), (h, b) = ends
        if g is not h:
            raise InvalidInput(f"source and target have different n ({g.n} and {h.n})")
        return g, a, b

    def _orbit_shortest(self, source: Mapping, graph, a: int, b: int) -> dict:
        n = graph.n
        bound = self._orbit_bound(n)
        codes, _ = graph.shortest_path(a, b, bound, max_expanded=self.limits.max_orbit_expanded)
        steps = [{"signs": self._signs(codes[0], n), "crossed": None}]
        for x, y in zip(codes, codes[1:]):
            nb = next(v for v in graph.neighbours(x) if v["code"] == y)
            t = tuple(p - 1 for p in nb["triple"])
            steps.append({"signs": self._signs(y, n), "crossed": {
                "triple": nb["triple"], "alignment": alignment(t, nb["middle"] - 1), "movers": nb["triple"],
                "witness": np.asarray(nb["wall"]).tolist(), "from": self._signs(x, n), "to": self._signs(y, n),
            }})
        return {
            "n": n, "over": "strata", "source": steps[0]["signs"], "target": steps[-1]["signs"],
            "target_state": None, "length": len(codes) - 1, "path": steps,
            "plan": self._plan_link(source, {"path": steps}, None, None, None, n),
        }

    def _orbit_bound(self, n: int):
        """The A* bound of n: from the (n-2)-point restrictions and their excess table when n - 2
        is stored (at n = 8 the n = 7 atlas already holds the n = 6 table), else from n - 1 by
        a search per target, else None (Hamming distance only)."""
        cache = self.__dict__.setdefault("_orbit_bounds", {})
        if n not in cache:
            pair, sub = self.atlases.get(n - 2), self.atlases.get(n - 1)
            if pair is not None:
                held = getattr(sub, "_bound", None)
                excess = held.excess if held is not None and held.n == n - 1 else excess_table(pair)
                cache[n] = PairBound(n, pair.strat.codes, excess)
            elif sub is not None:
                cache[n] = RestrictionBound(n, sub.strat.codes, sub.strat.edge_a, sub.strat.edge_b)
            else:
                cache[n] = None
        return cache[n]

    def _plan_link(self, source: Mapping, body: dict, kind, tgt_state, movable, n: int) -> dict | None:
        """The execute-ready request of POST /v1/plans/motion for this transition: single-point
        moves from the source configuration (only when the source was given as points)."""
        if source.get("points") is None:
            return None
        if tgt_state is not None:
            target = {"state": self._signs(tgt_state[1], n), "kind": tgt_state[0]}
        elif kind is not None:
            target = {"state": body["path"][-1]["signs"], "kind": kind}
        else:
            target = {"signs": body["path"][-1]["signs"]}
        req = {"points": source["points"], "target": target}
        if movable is not None:
            req["movable"] = sorted(set(movable))
        for key in ("up", "normal", "row_format"):
            if source.get(key) is not None:
                req[key] = source[key]
        return {"href": "/v1/plans/motion", "method": "POST", "body": req}

    def _avoided(self, atlas: Atlas, kind: str | None, avoid: Sequence[str], states: Sequence[Mapping]) -> list[int]:
        """Node indices (strata, or states of ``kind``) that a path may not visit."""
        n = atlas.n
        out: set[int] = set()
        for i, a in enumerate(avoid):
            code = self._code_for(a, n, f"avoid[{i}]")
            try:
                out.add(atlas.index_of(code) if kind is None else atlas.state_index(kind, code))
            except NotAStratum as exc:
                raise InvalidInput(f"avoid[{i}]: {exc}") from None
        for i, ref in enumerate(states):
            skind = ref.get("kind") or kind or "sn"
            if kind is not None and skind != kind:
                raise InvalidInput(f"avoid_states[{i}] is of kind {skind!r} but the search is over {kind!r}")
            if skind not in atlas.strat.states:
                raise InvalidInput(f"avoid_states[{i}]: unknown state kind {skind!r} for n={n}")
            code = self._code_for(ref["label"], n, f"avoid_states[{i}]")
            try:
                if kind is None:
                    out.update(atlas.members(skind, code).tolist())
                else:
                    out.add(atlas.state_index(kind, code))
            except NotAStratum as exc:
                raise InvalidInput(f"avoid_states[{i}]: {exc}") from None
        return sorted(out)

    def _crossings(self, atlas: Atlas, edges: list[int], mov) -> list[dict]:
        """The ``crossed`` bodies of a path's edges, their witnesses gathered in one step (at
        n = 7 each is a relabelled orbit representative)."""
        if not edges:
            return []
        idx = np.asarray(edges, dtype=np.int64)
        ew = atlas.strat.edge_witness
        witnesses = ew.tolist_at(idx) if isinstance(ew, Transported) else np.asarray(ew[idx]).tolist()
        triples = atlas._edge_points[idx].tolist()
        middles = np.asarray(atlas.strat.edge_middle)[idx].tolist()
        return [
            {
                "triple": [p + 1 for p in t],
                "alignment": alignment(tuple(t), m),
                "movers": [p + 1 for p in t if mov is None or p in mov],
                "witness": w,
            }
            for t, m, w in zip(triples, middles, witnesses)
        ]

    def _strata_path(self, atlas: Atlas, path: Path, mov) -> dict:
        names = [self._signs(atlas.codes[node], atlas.n) for node, _ in path.steps]
        crossed = self._crossings(atlas, [e for _, e in path.steps[1:]], mov)
        steps = [{"signs": names[0], "crossed": None}]
        for k, c in enumerate(crossed, 1):
            c["from"], c["to"] = names[k - 1], names[k]
            steps.append({"signs": names[k], "crossed": c})
        return {"path": steps}

    def _state_path(self, atlas: Atlas, kind: str, path: Path, mov) -> dict:
        labels, of = atlas.state_labels(kind), atlas.state_of(kind)
        crossed = self._crossings(atlas, [e for _, e in path.steps[1:]], mov)
        steps = [{"signs": self._signs(labels[path.steps[0][0]], atlas.n), "crossed": None}]
        for (prev, _), (node, edge), c in zip(path.steps, path.steps[1:], crossed):
            a, b = int(atlas.strat.edge_a[edge]), int(atlas.strat.edge_b[edge])
            if of[a] != prev:
                a, b = b, a
            c["from"] = self._signs(atlas.codes[a], atlas.n)
            c["to"] = self._signs(atlas.codes[b], atlas.n)
            steps.append({"signs": self._signs(labels[node], atlas.n), "crossed": c})
        return {"path": steps}
