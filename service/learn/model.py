"""The baseline state models: cloth-state distributions and the most populated state from a depth image.

:func:`train` reads a ``clothstrata simulate`` dataset, splits its episodes into a training and
a held-out set (``test_fraction``, seeded; all poses of an episode on one side), and fits two
scikit-learn extra-trees models on the features of :mod:`service.learn.features`:

- a regressor of the normalised distributions of every kind the dataset labels (``counts`` and
  each ``counts_K``: sn and sigma by default), clipped at 0 and renormalised per kind;
- a classifier of the most populated state of the first kind (its label; ties: the first in
  ``labels`` order).

Both are measured on the held-out set against a constant predictor trained on the same
training set (the mean distribution; the most frequent state): ``l1_model``, ``l1_constant``
(mean L1 distance of the first kind's distribution), ``accuracy_model``, ``accuracy_constant``,
and per kind under ``kinds``. The shipped model is the one measured (it is not refitted on the
held-out poses). Poses that did not settle are left out unless ``include_unsettled``; poses
with no vertex binned (every vertex on a wall) have no distribution and are left out too.

**File format** (:data:`VERSION`): the line ``CLOTHSTRATA-MODEL``, one line of JSON (the
header: ``format``, ``version``, kinds and labels, the image size, pixel size and camera
height trained on, the training ranges of depth and features, the held-out metrics), then a
pickle of the fitted estimators. The header is read and checked before anything is unpickled,
so a file of another version is refused with a clear message. Like every pickle, only load
model files you trust.

Predictions are approximate and say so: :meth:`StateModel.predict` answers with the model's
version and held-out error, and warnings when an image is unlike the training data.
"""

from __future__ import annotations

import io
import json
import pickle
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import ClothstrataError, InvalidInput
from .features import NAMES, feature_matrix, features

__all__ = ["StateModel", "ModelFileError", "train", "load_model", "VERSION", "FORMAT", "INSTALL"]

FORMAT = "clothstrata-state-model"
#: the model file format version this code writes and reads
VERSION = 1
MAGIC = b"CLOTHSTRATA-MODEL\n"
INSTALL = "pip install 'clothstrata[learn]'"
_MARGIN = 0.1  # a feature this share of its training range beyond it is "unlike the training data"


class ModelFileError(ClothstrataError):
    """A model file that cannot be used: missing, not a model, another format version."""


def _sklearn():
    try:
        import sklearn  # noqa: F401
        from sklearn.ensemble import ExtraTreesClassifier, ExtraTreesRegressor
    except ImportError as exc:
        raise InvalidInput(f"the state models need scikit-learn ({exc}); install it: {INSTALL}") from None
    return ExtraTreesRegressor, ExtraTreesClassifier


@dataclass
class StateModel:
    """A trained model: its header (JSON-ready) and the fitted estimators."""

    header: dict
    regressor: object
    classifier: object

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.header["image_shape"])

    def save(self, path) -> None:
        buf = io.BytesIO()
        buf.write(MAGIC)
        buf.write(json.dumps(self.header, sort_keys=True).encode() + b"\n")
        pickle.dump({"regressor": self.regressor, "classifier": self.classifier}, buf, protocol=pickle.HIGHEST_PROTOCOL)
        tmp = Path(str(path) + ".tmp")
        tmp.write_bytes(buf.getvalue())
        tmp.replace(path)

    def _split(self, flat: np.ndarray) -> dict:
        out, at = {}, 0
        for kind in self.header["kinds"]:
            k = len(self.header["labels"][kind])
            p = np.clip(flat[at:at + k], 0, None)
            s = p.sum()
            out[kind] = p / s if s > 0 else np.full(k, 1.0 / k)
            at += k
        return out

    def check_image(self, depth) -> tuple[np.ndarray, list[str]]:
        """(the image as float64, warnings): InvalidInput when it cannot be used at all (its
        shape is not the training shape, values not finite)."""
        d = np.asarray(depth)
        if d.dtype.kind not in "iuf":
            raise InvalidInput(f"a depth image holds numbers; got dtype {d.dtype}")
        if d.ndim != 2 or d.shape != self.shape:
            raise InvalidInput(
                f"the depth image must be {self.shape[0]} x {self.shape[1]} pixels (the size the model was trained on); "
                f"got shape {list(d.shape)}"
            )
        d = d.astype(np.float64)
        if not np.isfinite(d).all():
            raise InvalidInput("depth values must be finite numbers (metres); use the table's depth for no data")
        warnings = []
        lo, hi = self.header["depth_range"]
        span = max(hi - lo, 1e-3)
        below, above = int((d < lo - _MARGIN * span).sum()), int((d > hi + _MARGIN * span).sum())
        if below or above:
            warnings.append(
                f"{below + above} pixels are outside the depths trained on ({lo:.4g} to {hi:.4g} m from the camera; "
                f"the table at {self.header['camera_height']:.4g} m): the image is unlike the training data and "
                "the prediction may be far off"
            )
        return d, warnings

    def predict(self, depth) -> dict:
        """The predicted distributions, the most likely state, what the model is, and warnings."""
        d, warnings = self.check_image(depth)
        x = features(d, self.header["pixel"], self.header["camera_height"])
        lo, hi = np.asarray(self.header["feature_low"]), np.asarray(self.header["feature_high"])
        span = np.maximum(hi - lo, 1e-9)
        off = np.flatnonzero((x < lo - _MARGIN * span) | (x > hi + _MARGIN * span))
        if off.size:
            names = ", ".join(NAMES[i] for i in off[:5]) + (", ..." if off.size > 5 else "")
            warnings.append(
                f"the image is unlike the training data: {off.size} of {len(NAMES)} features are outside the ranges "
                f"trained on ({names}); the prediction may be far off"
            )
        if not (d < self.header["camera_height"] - 5e-4).any():
            warnings.append("no cloth is seen: every pixel is at the table's depth or beyond")
        dist = self._split(self.regressor.predict(x[None])[0])
        proba = self.classifier.predict_proba(x[None])[0]
        classes = list(self.classifier.classes_)
        best = int(np.argmax(proba))
        primary = self.header["kinds"][0]
        labels = self.header["labels"][primary]
        return {
            "kind": primary,
            "distribution": {k: {"labels": self.header["labels"][k], "histogram": v.round(6).tolist()} for k, v in dist.items()},
            "state": labels[int(classes[best])],
            "state_probability": round(float(proba[best]), 6),
            "approximate": True,
            "model": self.describe(),
            "warnings": warnings,
        }

    def describe(self) -> dict:
        h = self.header
        m = h["metrics"]
        return {
            "format": h["format"], "version": h["version"], "kinds": h["kinds"], "image_shape": h["image_shape"],
            "pixel": h["pixel"], "camera_height": h["camera_height"], "trained_on": h["n_train"], "held_out": h["n_test"],
            "l1_model": m["l1_model"], "l1_constant": m["l1_constant"], "accuracy_model": m["accuracy_model"],
            "accuracy_constant": m["accuracy_constant"],
            "error": f"held-out mean L1 error of the {h['kinds'][0]} distribution {m['l1_model']:.3f} "
                     f"(a constant predictor: {m['l1_constant']:.3f}); most populated state right "
                     f"{m['accuracy_model']:.0%} of the time (constant: {m['accuracy_constant']:.0%})",
        }


def load_model(path) -> StateModel:
    """The model of a file written by :meth:`StateModel.save` (or ModelFileError saying why not)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ModelFileError(f"no model file at {path} (train one with `clothstrata learn --data DATA.parquet --out {path}`)") from None
    except OSError as exc:
        raise ModelFileError(f"the model file {path} cannot be read: {exc.strerror or exc}") from None
    if not data.startswith(MAGIC):
        raise ModelFileError(f"{path} is not a clothstrata model file (written by `clothstrata learn`)")
    end = data.find(b"\n", len(MAGIC))
    try:
        header = json.loads(data[len(MAGIC):end])
    except ValueError:
        raise ModelFileError(f"{path}: the model file's header is damaged; train it again with `clothstrata learn`") from None
    if header.get("format") != FORMAT or header.get("version") != VERSION:
        raise ModelFileError(
            f"{path} is a model of format version {header.get('version')!r}; this clothstrata reads version {VERSION} "
            "only: train it again with `clothstrata learn` (or use the clothstrata that wrote it)"
        )
    _sklearn()
    try:
        parts = pickle.loads(data[end + 1:])
    except Exception as exc:  # noqa: BLE001 - a truncated file, or estimators of an incompatible scikit-learn
        raise ModelFileError(
            f"{path}: the model's estimators cannot be loaded ({type(exc).__name__}: {exc}); it was written with "
            f"scikit-learn {header.get('sklearn')}: train it again with `clothstrata learn`"
        ) from None
    return StateModel(header, parts["regressor"], parts["classifier"])


def _dataset(path, include_unsettled: bool):
    from ..sim.dataset import extra_kinds, load

    import pyarrow.parquet as pq

    try:
        names = pq.ParquetFile(path).schema_arrow.names
    except FileNotFoundError:
        raise InvalidInput(f"no such dataset file: {path}") from None
    except Exception as exc:  # noqa: BLE001
        raise InvalidInput(f"{path} is not a readable Parquet file: {exc}") from None
    more = extra_kinds(names)
    cols = ["episode", "settled", "depth", "pixel", "camera_height", "kind", "labels", "counts"]
    cols += [c for k in more for c in (f"labels_{k}", f"counts_{k}")]
    rows, dropped = [], {"unsettled": 0, "unbinned": 0}
    for r in load(path, cols):
        if not r["settled"] and not include_unsettled:
            dropped["unsettled"] += 1
        elif r["counts"].sum() == 0 or any(r[f"counts_{k}"].sum() == 0 for k in more):
            dropped["unbinned"] += 1
        else:
            rows.append(r)
    if not rows:
        raise InvalidInput(f"{path} has no settled pose with a distribution to learn from")
    kinds = [rows[0]["kind"]] + more
    key = lambda k: "labels" if k == kinds[0] else f"labels_{k}"  # noqa: E731
    labels = {k: rows[0][key(k)].tolist() for k in kinds}
    shape = rows[0]["depth"].shape
    for r in rows:
        if r["kind"] != kinds[0] or any(r[key(k)].tolist() != labels[k] for k in kinds):
            raise InvalidInput(f"{path}: the rows do not all label the same kinds and states")
        if r["depth"].shape != shape:
            raise InvalidInput(f"{path}: the depth images are not all {shape[0]} x {shape[1]}")
        if abs(r["pixel"] - rows[0]["pixel"]) > 1e-12 or r["camera_height"] != rows[0]["camera_height"]:
            raise InvalidInput(f"{path}: the images are not all from the same camera (pixel size, height)")
    return rows, kinds, labels, dropped


def _targets(rows, kinds):
    parts = []
    for i, k in enumerate(kinds):
        c = np.stack([r["counts"] if i == 0 else r[f"counts_{k}"] for r in rows]).astype(np.float64)
        parts.append(c / c.sum(axis=1, keepdims=True))
    return parts


def train(data, out, *, test_fraction: float = 0.25, seed: int = 0, include_unsettled: bool = False,
          estimators: int = 200) -> dict:
    """Train on the dataset ``data``, write the model to ``out`` and its metrics to
    ``out.metrics.json``; returns the metrics."""
    Regressor, Classifier = _sklearn()
    import sklearn

    if not (isinstance(test_fraction, float) and 0 < test_fraction < 1):
        raise InvalidInput(f"test_fraction must be a number strictly between 0 and 1; got {test_fraction!r}")
    t0 = time.perf_counter()
    rows, kinds, labels, dropped = _dataset(data, include_unsettled)
    episodes = np.unique([r["episode"] for r in rows])
    if episodes.size < 4:
        raise InvalidInput(f"{data} has {episodes.size} usable episodes; a training and a held-out split need at least 4")
    rng = np.random.default_rng(seed)
    n_test = min(max(1, int(round(test_fraction * episodes.size))), episodes.size - 1)
    held = set(rng.permutation(episodes)[:n_test].tolist())
    test = np.array([r["episode"] in held for r in rows])
    x = feature_matrix([r["depth"] for r in rows], [r["pixel"] for r in rows], [r["camera_height"] for r in rows])
    ys = _targets(rows, kinds)
    y = np.concatenate(ys, axis=1)
    state = np.argmax(ys[0], axis=1)  # the most populated state of the first kind (first on ties)
    xtr, xte = x[~test], x[test]
    reg = Regressor(n_estimators=estimators, random_state=seed, n_jobs=1).fit(xtr, y[~test])
    cls = Classifier(n_estimators=estimators, random_state=seed, n_jobs=1).fit(xtr, state[~test])
    pixel, cam = float(rows[0]["pixel"]), float(rows[0]["camera_height"])
    depths = np.concatenate([r["depth"][r["depth"] < cam - 5e-4] for r, t in zip(rows, test) if not t])
    header = {
        "format": FORMAT, "version": VERSION, "kinds": kinds, "labels": labels,
        "image_shape": list(rows[0]["depth"].shape), "pixel": pixel, "camera_height": cam,
        "depth_range": [float(depths.min()) if depths.size else cam, cam],
        "feature_low": xtr.min(axis=0).tolist(), "feature_high": xtr.max(axis=0).tolist(),
        "features": list(NAMES), "n_train": int((~test).sum()), "n_test": int(test.sum()),
        "estimators": estimators, "seed": seed, "sklearn": sklearn.__version__, "data": str(data),
    }
    model = StateModel(header, reg, cls)
    pred = np.stack([np.concatenate([v for v in model._split(p).values()]) for p in reg.predict(xte)])
    metrics, at = {"kinds": {}}, 0
    for k, yk in zip(kinds, ys):
        w = yk.shape[1]
        const = yk[~test].mean(axis=0)
        metrics["kinds"][k] = {
            "l1_model": float(np.abs(pred[:, at:at + w] - yk[test]).sum(axis=1).mean()),
            "l1_constant": float(np.abs(const[None] - yk[test]).sum(axis=1).mean()),
        }
        at += w
    majority = np.bincount(state[~test]).argmax()
    metrics.update(
        kind=kinds[0],
        l1_model=metrics["kinds"][kinds[0]]["l1_model"], l1_constant=metrics["kinds"][kinds[0]]["l1_constant"],
        accuracy_model=float((cls.predict(xte) == state[test]).mean()),
        accuracy_constant=float((state[test] == majority).mean()),
        n_train=header["n_train"], n_test=header["n_test"], episodes_held_out=sorted(int(e) for e in held),
        left_out=dropped, seconds=round(time.perf_counter() - t0, 3),
    )
    header["metrics"] = {k: metrics[k] for k in ("l1_model", "l1_constant", "accuracy_model", "accuracy_constant")}
    model.save(out)
    Path(str(out) + ".metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
    return metrics
