"""``model.json``: the versioned trained model that every emitter reads.

The file is canonical JSON (sorted keys, fixed indent), so the same data and seed give an
identical file. :func:`load_model` validates every field it relies on and rejects a malformed
or incompatible file with a :class:`~dsgen.errors.ModelFileError` naming the field.

Layout (schema version 1)::

    schema, schema_version, dsgen_version
    provenance   {seed, input_source, input_sha256, n_samples, n_trips}
    features     {names, thw_star_s, premises, norm_lo, norm_hi}
    clustering   {n_clusters, centres_norm, stats, stability_ari, numbering}
    anfis        {n_inputs, n_mfs, clusters: [{a, b, e, c}, ...], options}
    planes       [{coefficients, points, min_thw_s}, ...]
    split        {train_idx, test_idx, test_fraction}
    metrics      {test_accuracy, train_accuracy, per_cluster_accuracy, confusion_matrix}
    training     {train_rmse, check_rmse, step_size, best_epoch, epochs}
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dsgen import __version__
from dsgen.anfis.params import AnfisParams
from dsgen.errors import ModelFileError
from dsgen.io_util import atomic_write_text, dumps_json, sha256_bytes

SCHEMA = "dsgen-model"
SCHEMA_VERSION = 1


@dataclass(frozen=True, eq=False)
class TrainedModel:
    """A loaded, validated model file.

    Attributes:
        anfis: one ANFIS per cluster; index ``k - 1`` is cluster ``k`` (1 aggressive,
            2 least aggressive, 3 medium).
        norm_lo, norm_hi: min-max normalization ranges of the raw features, shape ``(n,)``.
        planes: per-cluster plane dicts ``{coefficients: [p0, p1, p2], points, min_thw_s}``:
            ``THW_hat = max(min_thw_s, p0 + p1 * THW_RMS_mean + p2 * TITH_norm)``.
        data: the whole JSON document, for fields the typed attributes do not cover.
        file_sha256: SHA-256 of the file's bytes (empty for a model not read from a file).
    """

    anfis: tuple[AnfisParams, ...]
    norm_lo: np.ndarray
    norm_hi: np.ndarray
    planes: tuple[dict[str, Any], ...]
    data: dict[str, Any] = field(repr=False)
    file_sha256: str = ""

    @property
    def n_clusters(self) -> int:
        return len(self.anfis)

    @property
    def n_inputs(self) -> int:
        return self.anfis[0].n_inputs

    @property
    def n_mfs(self) -> int:
        return self.anfis[0].n_mfs

    @property
    def feature_names(self) -> tuple[str, ...]:
        return tuple(self.data["features"]["names"])

    @property
    def thw_star_s(self) -> float:
        return float(self.data["features"]["thw_star_s"])

    @property
    def premises(self) -> dict[str, float]:
        return dict(self.data["features"]["premises"])

    @property
    def dsgen_version(self) -> str:
        return str(self.data["dsgen_version"])

    @property
    def metrics(self) -> dict[str, Any]:
        return dict(self.data.get("metrics", {}))


# --------------------------------------------------------------------------- validation helpers
class _Checker:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, expected: str) -> ModelFileError:
        return ModelFileError(f"field '{path}': {expected}", source=self.source)

    def get(self, obj: Any, key: str, path: str) -> Any:
        if not isinstance(obj, dict):
            raise self.fail(path, "expected an object")
        if key not in obj:
            raise self.fail(f"{path}.{key}" if path else key, "missing")
        return obj[key]

    def number(self, value: Any, path: str, *, positive: bool = False, nonzero: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(path, f"expected a finite number, got {json.dumps(value)[:40]}")
        if positive and value <= 0:
            raise self.fail(path, f"expected a number > 0, got {value}")
        if nonzero and value == 0:
            raise self.fail(path, "expected a non-zero number")
        return float(value)

    def array(self, value: Any, path: str, shape: tuple[int, ...], **kw: bool) -> np.ndarray:
        arr = self._nested(value, path, shape, **kw)
        return np.asarray(arr, dtype=np.float64).reshape(shape)

    def _nested(self, value: Any, path: str, shape: tuple[int, ...], **kw: bool) -> list:
        if not shape:
            return self.number(value, path, **kw)  # type: ignore[return-value]
        if not isinstance(value, list) or len(value) != shape[0]:
            got = f"{len(value)} entries" if isinstance(value, list) else type(value).__name__
            raise self.fail(path, f"expected a list of {shape[0]} entries, got {got}")
        return [self._nested(v, f"{path}[{i}]", shape[1:], **kw) for i, v in enumerate(value)]

    def integer(self, value: Any, path: str, lo: int, hi: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.fail(path, f"expected an integer in {lo}..{hi}, got {json.dumps(value)[:40]}")
        return value


def model_from_dict(data: Any, *, source: str = "<model>", file_sha256: str = "") -> TrainedModel:
    """Validate a model document and build a :class:`TrainedModel`."""
    ck = _Checker(source)
    if not isinstance(data, dict):
        raise ModelFileError("expected a JSON object at the top level", source=source)
    if data.get("schema") != SCHEMA:
        raise ModelFileError(f"not a dsgen model file (field 'schema' is {json.dumps(data.get('schema'))}, "
                             f"expected \"{SCHEMA}\")", source=source)
    version = ck.get(data, "schema_version", "")
    if version != SCHEMA_VERSION:
        raise ModelFileError(f"incompatible schema_version {json.dumps(version)}: this dsgen {__version__} "
                             f"reads schema_version {SCHEMA_VERSION}; retrain with `dsgen train`", source=source)
    ck.get(data, "dsgen_version", "")
    anfis = ck.get(data, "anfis", "")
    n = ck.integer(ck.get(anfis, "n_inputs", "anfis"), "anfis.n_inputs", 1, 8)
    m = ck.integer(ck.get(anfis, "n_mfs", "anfis"), "anfis.n_mfs", 2, 8)
    clusters = ck.get(anfis, "clusters", "anfis")
    if not isinstance(clusters, list) or not 2 <= len(clusters) <= 16:
        raise ck.fail("anfis.clusters", "expected a list of 2 to 16 ANFIS")
    params = []
    for k, cl in enumerate(clusters):
        p = f"anfis.clusters[{k}]"
        a = ck.array(ck.get(cl, "a", p), f"{p}.a", (n, m), nonzero=True)
        b = ck.array(ck.get(cl, "b", p), f"{p}.b", (n, m), positive=True)
        e = ck.array(ck.get(cl, "e", p), f"{p}.e", (n, m))
        c = ck.array(ck.get(cl, "c", p), f"{p}.c", (m**n,))
        params.append(AnfisParams(a=a, b=b, e=e, c=c))
    feats = ck.get(data, "features", "")
    names = ck.get(feats, "names", "features")
    if not isinstance(names, list) or len(names) != n or not all(isinstance(s, str) for s in names):
        raise ck.fail("features.names", f"expected {n} feature names")
    lo = ck.array(ck.get(feats, "norm_lo", "features"), "features.norm_lo", (n,))
    hi = ck.array(ck.get(feats, "norm_hi", "features"), "features.norm_hi", (n,))
    if np.any(hi <= lo):
        raise ck.fail("features.norm_hi", "expected every norm_hi > norm_lo")
    ck.number(ck.get(feats, "thw_star_s", "features"), "features.thw_star_s", positive=True)
    premises = ck.get(feats, "premises", "features")
    if not isinstance(premises, dict):
        raise ck.fail("features.premises", "expected an object")
    for key, val in premises.items():
        ck.number(val, f"features.premises.{key}")
    planes = ck.get(data, "planes", "")
    if not isinstance(planes, list) or len(planes) != len(params):
        raise ck.fail("planes", f"expected one plane per cluster ({len(params)})")
    for k, pl in enumerate(planes):
        p = f"planes[{k}]"
        ck.array(ck.get(pl, "coefficients", p), f"{p}.coefficients", (3,))
        ck.number(ck.get(pl, "min_thw_s", p), f"{p}.min_thw_s", positive=True)
    return TrainedModel(anfis=tuple(params), norm_lo=lo, norm_hi=hi, planes=tuple(planes), data=data,
                        file_sha256=file_sha256)


def load_model(path: str | os.PathLike[str]) -> TrainedModel:
    """Read and validate ``model.json``.

    Raises:
        ModelFileError: the file is missing, not JSON, of another schema version, or a field
            is missing or malformed (the message names the field and what was expected).
    """
    src = str(path)
    p = Path(path)
    if not p.is_file():
        raise ModelFileError("no such model file (create one with `dsgen train`)", source=src)
    raw = p.read_bytes()
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ModelFileError("not a UTF-8 JSON file", source=src) from None
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"not valid JSON: {exc.msg}", source=src, line=exc.lineno) from None
    return model_from_dict(data, source=src, file_sha256=sha256_bytes(raw))


def save_model(doc: dict[str, Any], path: str | os.PathLike[str]) -> TrainedModel:
    """Validate the model document *doc* and write it canonically and atomically to *path*."""
    text = dumps_json(doc)
    model = model_from_dict(json.loads(text), source=str(path), file_sha256=sha256_bytes(text.encode()))
    atomic_write_text(path, text)
    return model
