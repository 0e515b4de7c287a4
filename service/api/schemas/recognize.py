"""The answer of POST /v1/recognize: predicted state distributions from a depth image."""

from __future__ import annotations

from pydantic import BaseModel, Field

__all__ = ["Recognition", "PredictedDistribution", "ModelInfo"]


class PredictedDistribution(BaseModel):
    labels: list[str] = Field(description="every state of the kind for n = 5, in the order of /v1/mesh/distribution")
    histogram: list[float] = Field(description="the predicted share of the mesh's vertices in each state (sums to 1)")


class ModelInfo(BaseModel):
    format: str
    version: int = Field(description="the model file's format version")
    kinds: list[str]
    image_shape: list[int] = Field(description="[rows, columns]: the only image size accepted")
    pixel: float = Field(description="metres per pixel of the training images")
    camera_height: float = Field(description="the table's depth in the training images (metres)")
    trained_on: int
    held_out: int
    l1_model: float = Field(description="held-out mean L1 error of the first kind's distribution")
    l1_constant: float = Field(description="the same for a constant predictor trained on the same split")
    accuracy_model: float = Field(description="held-out accuracy of the most populated state")
    accuracy_constant: float
    error: str = Field(description="the held-out error in words")


class Recognition(BaseModel):
    kind: str = Field(description="the kind of `state`")
    distribution: dict[str, PredictedDistribution] = Field(description="per kind (sn, sigma, ...)")
    state: str = Field(description="the most likely most-populated state of `kind`")
    state_probability: float = Field(description="the classifier's probability of `state`")
    approximate: bool = Field(description="always true: a learned model, not the exact labelling of a mesh")
    model: ModelInfo
    warnings: list[str] = Field(description="e.g. when the image is unlike the training data")
