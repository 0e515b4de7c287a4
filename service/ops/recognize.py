"""Cloth states from a depth image, by a trained baseline model (``clothstrata learn``): approximate.

:class:`Recognizer` holds one model file: loaded on first use (so a server starts without
it, or with a bad one, and says why), then kept. :func:`read_depth` turns a request body into a
depth image: a ``.npy`` array of metres, or a 16-bit grayscale PNG of ``scale`` metres per unit
(default 0.001: millimetres, as RealSense-style depth cameras write them). A pixel with no depth
(0 in a PNG, NaN in a ``.npy``) is taken as the bare table, with a warning. The answer is :meth:`service.learn.model.StateModel.predict`'s.
"""

from __future__ import annotations

import io
import threading

import numpy as np

from ..core.errors import ClothstrataError, InvalidInput

__all__ = ["Recognizer", "ModelUnavailable", "read_depth", "MAX_PIXELS", "HOW_TO_CONFIGURE"]

#: the most pixels a depth image may have (width x height), checked before decoding
MAX_PIXELS = 4096 * 4096
HOW_TO_CONFIGURE = (
    "train a model with `clothstrata learn --data DATA.parquet --out MODEL` (from a `clothstrata simulate` "
    "dataset) and start the server with CLOTHSTRATA_MODEL=MODEL"
)
_NPY = b"\x93NUMPY"
_PNG = b"\x89PNG\r\n\x1a\n"


class ModelUnavailable(ClothstrataError):
    """No model is configured, or the configured one cannot be used; the message says what to do."""


def read_depth(body: bytes, scale: float = 0.001) -> tuple[np.ndarray, list[str]]:
    """(depth image (H, W) float64 metres, warnings) of a ``.npy`` or 16-bit PNG body."""
    if not (isinstance(scale, (int, float)) and np.isfinite(scale) and scale > 0):
        raise InvalidInput(f"scale must be a positive number of metres per PNG unit; got {scale!r}")
    if body.startswith(_NPY):
        try:
            d = np.load(io.BytesIO(body), allow_pickle=False)
        except Exception as exc:  # noqa: BLE001 - a truncated or foreign file: say so
            raise InvalidInput(f"the body is not a readable .npy file: {exc}") from None
        if d.dtype.kind not in "iuf" or d.ndim != 2:
            raise InvalidInput(f"a .npy depth image is a 2-D array of numbers (metres); got {d.ndim}-D of dtype {d.dtype}")
        d = d.astype(np.float64)
        if np.isinf(d).any():
            raise InvalidInput("depths must be finite (metres); NaN marks a pixel with no depth")
        missing = int(np.isnan(d).sum())
        return d, [f"{missing} pixels have no depth (NaN) and are taken as the bare table"] if missing else []
    if body.startswith(_PNG):
        from PIL import Image

        try:
            im = Image.open(io.BytesIO(body))
            w, h = im.size
            if w * h > MAX_PIXELS:
                raise InvalidInput(f"the PNG is {w} x {h} pixels; at most {MAX_PIXELS} pixels")
            if im.mode not in ("I;16", "I;16B", "I;16L", "I"):
                raise InvalidInput(f"a PNG depth image must be 16-bit grayscale; this one has mode {im.mode}")
            raw = np.asarray(im, dtype=np.float64)
        except InvalidInput:
            raise
        except Exception as exc:  # noqa: BLE001
            raise InvalidInput(f"the body is not a readable PNG: {exc}") from None
        warnings = []
        missing = int((raw == 0).sum())
        depth = raw * scale
        if missing:
            warnings.append(f"{missing} pixels have no depth (0) and are taken as the bare table")
        return np.where(raw == 0, np.nan, depth), warnings
    raise InvalidInput("the body must be a depth image: a .npy file (metres) or a 16-bit grayscale PNG (see scale)")


class Recognizer:
    """The model of ``path`` (None: no model configured), loaded once on first use."""

    def __init__(self, path: str | None):
        self.path = path
        self._model = None
        self._error: str | None = None
        self._lock = threading.Lock()

    def model(self):
        if self.path is None:
            raise ModelUnavailable(f"no state model is configured: {HOW_TO_CONFIGURE}")
        with self._lock:
            if self._model is None and self._error is None:
                from ..learn.model import ModelFileError, load_model

                try:
                    self._model = load_model(self.path)
                except (ModelFileError, InvalidInput) as exc:
                    self._error = str(exc)
            if self._error is not None:
                raise ModelUnavailable(f"the configured state model (CLOTHSTRATA_MODEL) cannot be used: {self._error}")
        return self._model

    def recognize(self, body: bytes, scale: float = 0.001) -> dict:
        """The model's answer for one depth image body (see :func:`read_depth`)."""
        model = self.model()
        depth, warnings = read_depth(body, scale)
        depth = np.where(np.isnan(depth), model.header["camera_height"], depth)
        out = model.predict(depth)
        out["warnings"] = warnings + out["warnings"]
        return out
