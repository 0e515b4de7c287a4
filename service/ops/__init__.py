"""The query operations of clothstrata, in process: what the HTTP API serves, without HTTP.

A notebook opens the store once and asks the same questions the routes answer; every method
returns plain JSON-ready values (dicts, lists, strings, numbers) with the same shape as the API's
bodies, and raises the core's exceptions (``service.core.errors``, ``service.core.graph.atlas``) or
:class:`NotStored` / :class:`PayloadTooLarge` from here, which the API maps to problem+json.

>>> from service.ops import Service                                     # doctest: +SKIP
>>> svc = Service.from_store("data/clothstrata.sqlite")                 # doctest: +SKIP
>>> svc.classify([[0, 0], [4, 0], [4, 3], [0, 3]])["signs"]             # doctest: +SKIP
'++++'
"""

from .base import Limits, NotStored, PayloadTooLarge, describe_kind
from .batch import BatchOps
from .classify import ClassifyOps
from .episodes import EpisodeOps
from .mesh import MeshOps
from .meshplans import MeshPlanOps
from .meta import MetaOps
from .pictures import PictureOps
from .plans import PlanOps
from .primitives import SimulatorUnavailable
from .states import StateOps
from .strata import StrataOps
from .trajectories import TrajectoryOps
from .transitions import TransitionOps

__all__ = ["Service", "Limits", "NotStored", "PayloadTooLarge", "SimulatorUnavailable", "describe_kind"]


class Service(StrataOps, ClassifyOps, BatchOps, TransitionOps, StateOps, PictureOps, MeshPlanOps, MeshOps, MetaOps, PlanOps,
              TrajectoryOps, EpisodeOps):
    """Every query over a set of stratifications (one per n), loaded once.

    A thin facade: each concern lives in its own module of :mod:`service.ops` as a mixin over
    :class:`~service.ops.base.ServiceBase` (the loaded atlases, limits and lookups).
    """
