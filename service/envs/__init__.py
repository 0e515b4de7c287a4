"""Gymnasium environments over the planner's closed loop (the optional ``[envs]`` extra).

>>> from service.envs import KeypointCloth                        # doctest: +SKIP
>>> env = KeypointCloth(store="data/clothstrata.sqlite", n=5)     # doctest: +SKIP
"""

from .keypoint_cloth import KeypointCloth

__all__ = ["KeypointCloth"]
