"""Bodies of the trajectory routes: frames of labelled points, and mesh trajectories."""

from __future__ import annotations

from pydantic import BaseModel, Field, model_validator

from .common import Coord, InPlane, Row, StrictInt, check_rows

__all__ = [
    "TrajectoryRequest",
    "TrajectoryFrame",
    "WallEvent",
    "StateChange",
    "Touch",
    "TrajectorySummary",
    "TrajectoryLabels",
    "MeshTrajectoryRequest",
    "MeshFrame",
    "MeshTrajectory",
]


def _check_frames(frames, row_format) -> None:
    size = None
    for f, frame in enumerate(frames):
        check_rows(frame, row_format, f"frames[{f}]")
        if size is None:
            size = len(frame)
        elif len(frame) != size:
            raise ValueError(f"frames[{f}] has {len(frame)} points; frames[0] has {size}: every frame holds the same labelled points")
    dims = {len(frame[0]) for frame in frames if frame}
    if len(dims) > 1:
        raise ValueError(f"frames: every point must have the same number of coordinates; got {sorted(dims)}")


class TrajectoryRequest(InPlane):
    """Frames T x n x (2|3) of the same labelled points p1..pn; points move linearly between frames."""

    frames: list[list[Row | None]] = Field(min_length=1, description="frame f is [p1, ..., pn] at time times[f]")
    times: list[Coord] | None = Field(
        default=None, description="strictly increasing, one per frame (default: the frame indices 0, 1, ...)"
    )

    @model_validator(mode="after")
    def _shape(self):
        _check_frames(self.frames, self.row_format)
        if self.times is not None:
            if len(self.times) != len(self.frames):
                raise ValueError(f"times has {len(self.times)} entries; there are {len(self.frames)} frames")
            for k in range(1, len(self.times)):
                if not self.times[k] > self.times[k - 1]:
                    raise ValueError(
                        f"times must be strictly increasing; times[{k}] = {self.times[k]} <= times[{k - 1}] = {self.times[k - 1]}"
                    )
        return self


class TrajectoryFrame(BaseModel):
    signs: str = Field(description="exact signs of the frame; `0` marks a collinear triple")
    stratum: str | None = Field(description="the stored stratum (its signs; details at /v1/strata/{signs}); null on a wall")
    states: dict[str, str] = Field(description="kind -> state label (empty on a wall)")
    degenerate: list[list[int]] = Field(
        description="triples (1-based) exactly on a wall in this frame: the first 32 (each is a `0` in `signs`; `degenerate_count` counts them all)"
    )
    degenerate_count: int = Field(default=0, description="how many triples are degenerate (`degenerate` lists the first 32)")


class StateChange(BaseModel):
    before: str
    after: str


class WallEvent(BaseModel):
    t: float = Field(description="the exact time of the event, correctly rounded (units of `times`, else frame indices)")
    frame: int = Field(description="the index of the interval's first frame (t in [t_frame, t_frame+1))")
    triple: list[int] = Field(description="the triple (1-based) whose sign changes")
    alignment: str | None = Field(description="`i-j-k`: p_j passes between p_i and p_k (null when two of them coincide)")
    kind: str = Field(description="`cross`, or `enter` / `leave` a wall the triple stays on for whole intervals")
    before: str = Field(description="signs just before the event")
    after: str = Field(description="signs just after the event (and every event simultaneous with it)")
    simultaneous: bool = Field(description="other events happen at exactly the same time")
    adjacent: bool | None = Field(description="before and after are a stored adjacency (null when not both strata)")
    codimension2: bool = Field(description="the motion passes through a codimension-2 point (simultaneous, or not adjacent)")
    states_changed: dict[str, StateChange] = Field(description="kinds whose state changes at this event")


class Touch(BaseModel):
    t: float
    frame: int
    triple: list[int] = Field(description="a triple that touches a wall and keeps its sign")


class TrajectorySummary(BaseModel):
    frames: int
    events: int
    simultaneous: int
    codimension2: int
    touches: int


class TrajectoryLabels(BaseModel):
    n: int
    stored: bool
    frames: list[TrajectoryFrame]
    events: list[WallEvent] = Field(description="every sign change between frames, in time order")
    touches: list[Touch]
    summary: TrajectorySummary
    warnings: list[str]


class MeshTrajectoryRequest(InPlane):
    """A mesh trajectory: frames T x V x (2|3) of the same vertices, and its 4 corners."""

    frames: list[list[Row]] = Field(min_length=1, description="frame f holds every vertex (0-based indices)")
    corners: list[StrictInt] = Field(min_length=4, max_length=4, description="the 4 corner vertex indices p1..p4")
    kind: str = Field(default="sn", max_length=64, description="a state kind of n = 5")
    m: StrictInt = Field(default=5, description="subset size (the mesh routes' m)")
    tolerance: Coord | None = Field(default=None, ge=0, description="the mesh routes' tolerance (default: theirs)")

    @model_validator(mode="after")
    def _shape(self):
        _check_frames(self.frames, self.row_format)
        return self


class MeshFrame(BaseModel):
    counts: list[int] = Field(description="vertices per state, in `labels` order")
    histogram: list[float]
    binned: int
    on_wall: int = Field(description="how many vertices lie on a wall in this frame")


class MeshTrajectory(BaseModel):
    kind: str
    m: int
    labels: list[str]
    frames: list[MeshFrame]
    changes: list[int] = Field(description="frames whose counts differ from the previous frame's")
    warnings: list[str]
