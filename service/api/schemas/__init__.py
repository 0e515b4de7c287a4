"""Request and response bodies of the API (pydantic), strict at the edge: one module per concern.

Numbers are strict: a boolean or a string is never a number, NaN and infinity are refused, and
an integer coordinate must satisfy |x| <= 2**53 so that it is represented exactly. Every list of
points has rows of one length (2 or 3). Counts beyond the documented limits are 413, checked by
the operations (``service.ops.Limits``), not here, so that they are not reported as 422.

Shared field types live in :mod:`.common`; a new concern adds its own module and re-exports
its public models here.
"""

from .classify import ClassifyBatch, ClassifyRequest, ClassifyResult, Noise, Probabilities
from .common import Coord, InPlane, Normal, Point, Row, RowFormat, Signs, Strict, StrictInt, Tolerance, Up, check_rows
from .mesh import (
    MeshBody,
    MeshDistance,
    MeshDistanceRequest,
    MeshDistribution,
    MeshRequest,
)
from .meta import Live, Meta, Ready
from .pictures import DistancesPictureRequest, ZonesPictureRequest
from .plans import MotionPlan, PlanCrossing, PlanRequest, PlanStep, PlanTarget, PlanTargetState
from .states import StateGraph, StateItem, StatesList
from .strata import NeighborItem, Neighbors, Stratum
from .trajectories import (
    MeshFrame,
    MeshTrajectory,
    MeshTrajectoryRequest,
    StateChange,
    Touch,
    TrajectoryFrame,
    TrajectoryLabels,
    TrajectoryRequest,
    TrajectorySummary,
    WallEvent,
)
from .transitions import (
    Crossing,
    PathStep,
    SourceSpec,
    StateRef,
    TargetSpec,
    TargetState,
    Transition,
    TransitionRequest,
)

__all__ = [
    "Coord",
    "InPlane",
    "Normal",
    "Point",
    "Row",
    "RowFormat",
    "Up",
    "check_rows",
    "Signs",
    "Strict",
    "StrictInt",
    "Tolerance",
    "ClassifyRequest",
    "ClassifyResult",
    "ClassifyBatch",
    "Noise",
    "Probabilities",
    "Stratum",
    "NeighborItem",
    "Neighbors",
    "SourceSpec",
    "TargetSpec",
    "StateRef",
    "TransitionRequest",
    "Crossing",
    "PathStep",
    "TargetState",
    "Transition",
    "StateItem",
    "StatesList",
    "StateGraph",
    "MeshBody",
    "MeshRequest",
    "MeshDistribution",
    "MeshDistanceRequest",
    "MeshDistance",
    "ZonesPictureRequest",
    "DistancesPictureRequest",
    "PlanTarget",
    "PlanRequest",
    "PlanCrossing",
    "PlanStep",
    "PlanTargetState",
    "MotionPlan",
    "TrajectoryRequest",
    "TrajectoryFrame",
    "TrajectoryLabels",
    "TrajectorySummary",
    "WallEvent",
    "StateChange",
    "Touch",
    "MeshTrajectoryRequest",
    "MeshFrame",
    "MeshTrajectory",
    "Meta",
    "Live",
    "Ready",
]
