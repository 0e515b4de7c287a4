"""Bodies of the strata routes: a stratum and its neighbours."""

from __future__ import annotations

from pydantic import BaseModel, Field

from .common import SignsOut, StatesMap

__all__ = ["Stratum", "OrbitStratum", "OrbitInfo", "NeighborItem", "Neighbors"]


class OrbitInfo(BaseModel):
    """Where a stratum of an n held by its S_n orbits (n = 8) sits in its orbit."""

    label: SignsOut = Field(description="the orbit's lowest member (its S_n-state label)")
    relabelling: list[int] = Field(
        description="g (1-based): the configuration points[g] has the label's signs"
    )
    stabiliser_order: int = Field(description="relabellings that fix the label")
    size: int = Field(description="strata in the orbit: n! / stabiliser_order")


class Stratum(BaseModel):
    n: int
    signs: SignsOut
    minus_count: int = Field(description="Hamming distance from sigma*, the all-`+` stratum")
    degree: int = Field(description="number of adjacent strata")
    internal: bool = Field(description="some point lies inside the triangle of three others")
    witness: list[list[int]] = Field(description="an integer configuration realising exactly these signs")
    states: StatesMap = Field(description="kind -> label of the state containing the stratum")


class OrbitStratum(Stratum):
    """A stratum of an n held by its S_n orbits (n = 8): ``states`` has the S_n and cyclic states."""

    orbit: OrbitInfo = Field(description="the stratum's S_n orbit and the relabelling to its lowest member")


class NeighborItem(BaseModel):
    signs: SignsOut
    triple: list[int] = Field(description="the crossed wall: d_ijk changes sign (1-based, i<j<k)")
    alignment: str = Field(
        description="`i-j-k`: on the wall p_j lies between p_i and p_k (appendix A)",
        json_schema_extra={"pattern": r"^[0-9]+-[0-9]+-[0-9]+$"},
    )
    witness: list[list[int]] = Field(description="exactly this triple collinear, every other sign as in both strata")


class Neighbors(BaseModel):
    signs: SignsOut
    neighbors: list[NeighborItem]
