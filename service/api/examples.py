"""The OpenAPI examples of every operation ("Try it out" runs each against the n <= 6 store).

A test sends every example of the schema and expects a 2xx answer.
"""

from __future__ import annotations

__all__ = [
    "CLASSIFY",
    "SIGNS",
    "TRANSITIONS",
    "N",
    "KIND",
    "MESH",
    "MESH_DISTANCE",
    "PLANS",
    "TRAJECTORY",
    "MESH_TRAJECTORY",
]


def _ex(summary: str, value, description: str = "") -> dict:
    out = {"summary": summary, "value": value}
    if description:
        out["description"] = description
    return out


CLASSIFY = {
    "square": _ex("Four corners of a flat cloth", {"points": [[0, 0], [4, 0], [4, 3], [0, 3]]},
                  "Counter-clockwise convex position: sigma*, the all-`+` stratum."),
    "corner_fold": _ex(
        "Corners and a mid point, 3D, corner 3 folded over the middle",
        {"points": [[0, 0, 0], [0.6, 0, 0], [0.2, 0.15, 0.02], [0, 0.4, 0], [0.3, 0.2, 0.01]]},
        "3D points are projected onto the table plane z = 0, seen from above.",
    ),
    "near_wall": _ex(
        "A point 1 mm off the line p1 p2, tolerance 1 cm",
        {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0.001]], "tolerance": 0.01},
        "The triple 1,2,5 is reported degenerate and both strata resolving it are listed.",
    ),
    "softgym_y_up": _ex(
        "SoftGym / PyFleX particles: rows x, y, z, inverse mass, y up",
        {
            "points": [[0.0, 0.005, 0.0, 1.0], [0.0, 0.005, 0.5, 1.0], [0.7, 0.009, 0.5, 1.0], [0.7, 0.009, 0.0, 1.0]],
            "up": "y",
            "row_format": "xyzw",
        },
        "Corners counter-clockwise seen from above (looking down y): `++++`. Without `up` the answer "
        "would carry a warning; without `row_format` rows of 4 are refused.",
    ),
    "occluded": _ex(
        "An occluded corner (null)",
        {"points": [[0, 0], [4, 0], None, [0, 3]]},
        "`consistent` lists the 7 stored strata agreeing with the known points' signs, `possible` counts "
        "strata and states per kind, `states` keeps the kinds on which they all agree.",
    ),
    "noise": _ex(
        "Perception noise: 5 mm standard deviation on every point, 10^4 samples",
        {
            "points": [[0, 0], [0.4, 0], [0.4, 0.3], [0, 0.3], [0.1, 0.2], [0.3, 0.02]],
            "noise": {"sigma": 0.005, "samples": 10000, "seed": 0},
        },
        "`probabilities` gives every stratum and state reached, the most likely one, the probability "
        "that the reported stratum is wrong, and the 95 % half-width of every probability.",
    ),
    "batch": _ex(
        "A batch of two configurations",
        {"configurations": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [0, 1], [1, 0]]]},
    ),
    "seven_points": _ex(
        "Seven points (beyond the store)",
        {"points": [[0, 0], [6, 0], [7, 4], [3, 7], [-1, 4], [2, 2], [4, 3]]},
        "Signs, validity and the S_n-state label; no stored stratum exists for n = 7.",
    ),
}

SIGNS = {
    "sigma_star_4": _ex("sigma* for 4 points", "++++"),
    "internal_4": _ex("p4 inside the triangle p1 p2 p3", "++-+"),
    "sigma_star_6": _ex("sigma* for 6 points", "++++++++++++++++++++"),
}

TRANSITIONS = {
    "flip_over": _ex(
        "Turn four corners over (counter-clockwise to clockwise)",
        {"source": {"signs": "++++"}, "target": {"signs": "----"}},
    ),
    "grasped_corners": _ex(
        "Move only the grasped corners 1 and 2 until p5 is in another S_n-state",
        {
            "source": {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]},
            "target": {"state": "+++++++---", "kind": "sn"},
            "movable": [1, 2],
        },
        "The target is the nearest stratum of the state; every crossing moves point 1 or 2.",
    ),
    "avoid_a_state": _ex(
        "Turn 5 points over without ever having two of them inside the hull",
        {
            "source": {"signs": "++++++++++"},
            "target": {"signs": "----------"},
            "avoid_states": [{"kind": "sn", "label": "+++++++---"}],
        },
    ),
    "over_sigma_states": _ex(
        "The same over the quotient graph of sigma*-states",
        {"source": {"signs": "++++++++++"}, "target": {"signs": "----------"}, "over": "sigma"},
    ),
}

N = {"five": _ex("5 points", 5), "six": _ex("6 points", 6)}  # any n with any kind below
KIND = {
    "sn": _ex("S_n-states", "sn"),
    "sigma": _ex("sigma*-states", "sigma"),
    "gamma_mn_4": _ex("Gamma(4,n)-states", "gamma_mn_4"),
}

_XS, _YS = (0.0, 0.2, 0.4, 0.6), (0.0, 0.2, 0.4)
_GRID = [[x, y, 0.0] for y in _YS for x in _XS]  # vertex 4*row + column
_CORNERS = [0, 3, 11, 8]
_FOLDED = [list(v) for v in _GRID]
_FOLDED[11] = [0.3, 0.25, 0.01]  # corner 11 carried over the middle

MESH = {
    "flat_grid": _ex(
        "A flat 4x3 cloth",
        {"vertices": _GRID, "corners": _CORNERS, "kind": "sn"},
        "Vertices on the border lie on walls (collinear with two corners) and are listed in on_wall.",
    ),
    "corner_fold": _ex(
        "The same cloth with corner 11 folded onto the middle, sigma*-states",
        {"vertices": _FOLDED, "corners": _CORNERS, "kind": "sigma"},
    ),
}

MESH_DISTANCE = {
    "flat_vs_fold": _ex(
        "Flat cloth against corner fold",
        {
            "meshes": [
                {"vertices": _GRID, "corners": _CORNERS},
                {"vertices": _FOLDED, "corners": _CORNERS},
            ],
            "kind": "sn",
        },
    )
}

_CLOTH = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]  # four corners and a mid point
PLANS = {
    "fold_corner": _ex(
        "Fold corner 3 over the middle (only corner 3 is grasped)",
        {"points": _CLOTH, "target": {"signs": "+++-+--+++"}, "movable": [3]},
        "One step: p3 crosses the line p2 p4 (alignment 2-3-4) and every other point stays put.",
    ),
    "grasped_corners_to_a_state": _ex(
        "Grasped corners 1 and 2 until p5 is in another S_n-state, on a 6 x 5 table",
        {"points": _CLOTH, "target": {"state": "+++++++---", "kind": "sn"}, "movable": [1, 2],
         "clearance": 0.02, "bounds": [[-1, -1], [5, 4]]},
        "Every point placed keeps 2 % of the cloth's diagonal from every wall through it.",
    ),
    "softgym_rows": _ex(
        "SoftGym particles (y up, rows x, y, z, inverse mass): turn the cloth over",
        {"points": [[0, 0.01, 0, 1], [0.4, 0.01, 0, 1], [0.4, 0.01, -0.3, 1], [0, 0.01, -0.3, 1]],
         "up": "y", "row_format": "xyzw", "target": {"signs": "----"}},
        "Waypoints come back as rows of 4 in the input's frame; each moved point keeps its height y.",
    ),
}

TRAJECTORY = {
    "corner_over_edge": _ex(
        "Corner 4 carried across the diagonal p1 p3 and the edge p1 p2",
        {"frames": [[[0, 0], [4, 0], [4, 3], [1, 2]], [[0, 0], [4, 0], [4, 3], [3, -2]]], "times": [0.0, 2.0]},
        "p4 moves linearly from (1, 2) to (3, -2): it crosses the line p1 p3 at t = 5/11 and the line "
        "p1 p2 at t = 1, exactly, in time order.",
    ),
    "double_crossing": _ex(
        "One wall crossed and re-crossed between two frames (a low frame rate)",
        {"frames": [[[-1, 1], [0.25, -1], [0, 0]], [[1, 1], [0.25, 1], [0, 0]]]},
        "d_123 = (2t-1)^2 - 1/4: + at both frames, - in between; events at t = 0.25 and t = 0.75.",
    ),
}

MESH_TRAJECTORY = {
    "fold_in_three_frames": _ex(
        "A 4x3 cloth whose corner 11 is folded over the middle",
        {
            "frames": [_GRID, [[0.45, 0.35, 0.005] if i == 11 else v for i, v in enumerate(_GRID)], _FOLDED],
            "corners": _CORNERS,
            "kind": "sn",
        },
    )
}
