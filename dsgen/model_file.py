"""``model.json``: the versioned trained model that every emitter reads.

The file is canonical JSON (sorted keys, fixed indent), so the same data and seed give an
identical file. :func:`load_model` validates every field it relies on and rejects a malformed
or incompatible file with a :class:`~dsgen.errors.ModelFileError` naming the field.

Every number is checked against the range the pipeline can represent (:data:`BOUNDS`), so a
model that loads goes through the spec, the emitters and the float evaluation without an
overflow. What a command needs beyond a valid fuzzy inference system is one rule, in one
place: a model is of kind :data:`DRIVING_STYLE` when its inputs are the application's three
features in their order (:func:`driving_style_problem`); the commands that compute those
features (``classify``, ``personalize``, ``verify --cosim``) call :func:`require_driving_style`
before any work, the others (``spec``, ``fidelity``, ``emit-vhdl``, ``verify --vhdl``/``--c``)
take any model, and ``emit-c`` writes the application for a driving-style model and the
accelerator's C alone (driver, C model, mock AXI) for any other.

Layout (schema version 1)::

    schema, schema_version, dsgen_version
    provenance   {seed, input_source, input_sha256, n_samples, n_trips}
    features     {names, thw_star_s, premises, norm_lo, norm_hi}
    clustering   {n_clusters, centres_norm, stats, stability_ari, numbering}
    anfis        {n_inputs, n_mfs, rules?, classifier?, clusters: [{a, b, e, c} | {mfs, c}, with optional output], options}
    planes       [{coefficients, points, min_thw_s}, ...]
    split        {train_idx, test_idx, test_fraction}
    metrics      {test_accuracy, train_accuracy, per_cluster_accuracy, confusion_matrix}
    training     {train_rmse, check_rmse, step_size, best_epoch, epochs}

``anfis.clusters`` holds 1 to 16 networks (:data:`NETWORKS_RANGE`); one network is a
regressor (nothing to classify), two or more the one-vs-rest outputs of a classifier unless
``anfis.classifier`` is ``false``: then they are the outputs of a regressor, and the design has no
CLASS register (:attr:`TrainedModel.is_classifier`; absent means true, so every model written
before the field means what it meant).
Each network gives its MFs in one of two ways (a backward-compatible extension of version 1):

* ``a``, ``b``, ``e`` (``n x m`` each): generalized bells on the unit axis, what dsgen's
  trainer writes (:class:`~dsgen.anfis.params.AnfisParams`); every model written before the
  extension has this form and means exactly what it meant;
* ``mfs``: ``n`` lists of ``m`` objects ``{"type": "trimf", "params": [...]}``, any MATLAB input
  MF type of :mod:`dsgen.fis.mf`, mixed freely across inputs and MFs, with its parameters on
  the unit axis of the input (``u = (x - norm_lo) / (norm_hi - norm_lo)``, :func:`dsgen.fis.mf.to_unit`),
  each within the bound of its role (:data:`MF_ROLE_BOUNDS`) and as MATLAB checks them.

``anfis.n_mfs`` may be one count per input and ``anfis.rules`` a rule list (MF ``j``, ``0`` unused,
``-j`` NOT), with ``anfis.rule_weights``, ``anfis.defuzz`` (``wtaver``, ``wtsum``), ``anfis.and_method``
(``prod``, ``min``), ``anfis.rule_connectives`` (1 AND, 2 OR per rule) and ``anfis.or_method`` (``max``,
``probor``), shared by every
network: ``docs/rules.md``. A network may name its output: ``output: {"name": ..., "range": [lo, hi]}`` (an imported FIS output's
``Range``, in its own units), which the fidelity figure is relative to.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dsgen import __version__
from dsgen.anfis.params import (
    AND,
    AND_METHODS,
    DEFUZZ_METHODS,
    OR,
    OR_METHODS,
    AnfisParams,
    UnitMf,
    linear_to_unit,
)
from dsgen.errors import DsgenError, ModelFileError
from dsgen.features import FEATURE_NAMES, Premises
from dsgen.fis.errors import MfParamError
from dsgen.fis.mf import MF_TYPES
from dsgen.io_util import atomic_write_text, dumps_json, sha256_bytes
from dsgen.limits import INPUTS_RANGE, mfs_range

SCHEMA = "dsgen-model"
SCHEMA_VERSION = 1

#: Largest magnitude of a consequent, plane coefficient, MF centre or width, normalization
#: bound and premise. Consequents are the reason: ``|y| <= max|c|`` (a weighted average), and
#: with ``|c| <= 1e6 < 2**20`` the 32-bit output word keeps at least 11 fraction bits; trained
#: consequents stay within a few units (ridge-regularized least squares), plane coefficients
#: are seconds per second of headway, MF centres and widths live on the normalized [0, 1].
MAX_ABS_VALUE: float = 1e6
#: Smallest MF width ``|a|`` (the training guard's default, ``TrainOptions.min_width``).
MIN_ABS_WIDTH: float = 1e-6
#: MF slope ``b`` range: the training guard's default minimum (``TrainOptions.min_slope``) up to
#: a bell so steep that it is a rectangle at any input resolution (``2 b`` stays a modest power).
MIN_SLOPE: float = 1e-3
MAX_SLOPE: float = 1e3
#: Smallest normalization span ``norm_hi - norm_lo``: the features CSV has 6 decimals.
MIN_NORM_SPAN: float = 1e-6
#: Largest time headway a model may name (s), for THW* and the planes' floor ``min_thw_s``:
#: more than twice the largest THW_RMS that still counts as following (4.5 s).
MAX_THW_S: float = 10.0

#: The kinds of model: every valid model is a fuzzy inference system (``generic``); a
#: ``driving-style`` one also has the application's inputs (see :func:`driving_style_problem`).
DRIVING_STYLE = "driving-style"
GENERIC = "generic"
#: The commands that accept a model of any kind (named in the refusal of the others).
ANY_KIND_COMMANDS = "spec, fidelity, emit-vhdl, emit-c (the accelerator's C alone) and verify --vhdl/--c"


def _num(v: float) -> str:
    """*v* for a message, short and exact: ``1e6``, ``-2e6``, ``0.001``, ``10.000001``, ``1e308``."""
    v = float(v)
    text = f"{v:g}" if float(f"{v:g}") == v else repr(v)
    mant, sep, exp = text.partition("e")
    return f"{mant}e{int(exp)}" if sep else text


@dataclass(frozen=True)
class Bound:
    """The accepted values of a model number: ``lo <= x <= hi`` (``lo < x`` when *lo_open*),
    where ``x`` is the value, or its magnitude when *magnitude*; ``None``: no limit."""

    lo: float | None = None
    hi: float | None = None
    magnitude: bool = False
    lo_open: bool = False

    def admits(self, value: float) -> bool:
        x = abs(value) if self.magnitude else value
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            return False
        return self.hi is None or x <= self.hi

    def __str__(self) -> str:
        text = "|value|" if self.magnitude else "value"
        if self.lo is not None:
            text = f"{_num(self.lo)} {'<' if self.lo_open else '<='} {text}"
        return text if self.hi is None else f"{text} <= {_num(self.hi)}"


#: The range of every number of a model, by kind of field (the fields are listed in
#: :func:`model_from_dict`).
BOUNDS: dict[str, Bound] = {
    "consequent": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "mf_width": Bound(lo=MIN_ABS_WIDTH, hi=MAX_ABS_VALUE, magnitude=True),
    "mf_slope": Bound(lo=MIN_SLOPE, hi=MAX_SLOPE),
    "mf_centre": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "norm_bound": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "plane_coefficient": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "headway_s": Bound(lo=0.0, hi=MAX_THW_S, lo_open=True),
    "premise": Bound(lo=0.0, hi=MAX_ABS_VALUE, lo_open=True),
    "mf_steepness": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "output_bound": Bound(hi=MAX_ABS_VALUE, magnitude=True),
    "rule_weight": Bound(lo=0.0, hi=1.0),
}

#: The bound of an MF parameter given by type (``mfs``), by its role (:data:`dsgen.fis.mf.ROLES`):
#: a position as a bell's centre, a width as a bell's width, a bell's exponent as its slope ``b``,
#: a sigmoid's steepness (per unit of the normalized input) up to the largest magnitude.
MF_ROLE_BOUNDS: dict[str, str] = {
    "position": "mf_centre",
    "width": "mf_width",
    "shape": "mf_slope",
    "slope": "mf_steepness",
}
#: How many networks a model holds (``anfis.clusters``).
NETWORKS_RANGE: tuple[int, int] = (1, 16)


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
        source: where the model came from (the file name in messages).
        kind: :data:`DRIVING_STYLE` or :data:`GENERIC` (a property, :func:`driving_style_problem`).
    """

    anfis: tuple[AnfisParams, ...]
    norm_lo: np.ndarray
    norm_hi: np.ndarray
    planes: tuple[dict[str, Any], ...]
    data: dict[str, Any] = field(repr=False)
    file_sha256: str = ""
    source: str = "<model>"

    @property
    def kind(self) -> str:
        """:data:`DRIVING_STYLE` or :data:`GENERIC` (see :func:`driving_style_problem`)."""
        return GENERIC if driving_style_problem(self) else DRIVING_STYLE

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

    @property
    def is_classifier(self) -> bool:
        """True when the largest output of the networks names the class (the CLASS register).

        ``anfis.classifier`` when the model says (``false``: a regressor with several outputs,
        as ``dsgen fis import`` writes for a FIS of several outputs); absent, two or more networks
        are a classifier (the driving-style model's one-vs-rest networks). One network is always a
        regressor.
        """
        return self.n_clusters >= 2 and bool(self.data["anfis"].get("classifier", True))

    @property
    def output_ranges(self) -> tuple[tuple[float, float], ...] | None:
        """Each network's output range ``(lo, hi)`` (``anfis.clusters[k].output.range``), or
        ``None`` unless every network names one (an imported FIS does; a trained model does not)."""
        outs = [cl.get("output") for cl in self.data["anfis"]["clusters"]]
        if not all(isinstance(o, dict) for o in outs):
            return None
        return tuple((float(o["range"][0]), float(o["range"][1])) for o in outs)

    @property
    def output_names(self) -> tuple[str, ...] | None:
        """Each network's output name (``anfis.clusters[k].output.name``), or ``None`` (see :attr:`output_ranges`)."""
        outs = [cl.get("output") for cl in self.data["anfis"]["clusters"]]
        if not all(isinstance(o, dict) for o in outs):
            return None
        return tuple(str(o["name"]) for o in outs)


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

    def number(self, value: Any, path: str, bound: str) -> float:
        """*value* as a float, refused unless it is a finite number within ``BOUNDS[bound]``."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(path, f"expected a finite number, got {json.dumps(value)[:40]}")
        if not BOUNDS[bound].admits(value):
            raise self.fail(path, f"expected {BOUNDS[bound]}, got {_num(value)}")
        return float(value)

    def array(self, value: Any, path: str, shape: tuple[int, ...], bound: str) -> np.ndarray:
        arr = self._nested(value, path, shape, bound)
        return np.asarray(arr, dtype=np.float64).reshape(shape)

    def _nested(self, value: Any, path: str, shape: tuple[int, ...], bound: str) -> list:
        if not shape:
            return self.number(value, path, bound)  # type: ignore[return-value]
        if not isinstance(value, list) or len(value) != shape[0]:
            got = f"{len(value)} entries" if isinstance(value, list) else type(value).__name__
            raise self.fail(path, f"expected a list of {shape[0]} entries, got {got}")
        return [self._nested(v, f"{path}[{i}]", shape[1:], bound) for i, v in enumerate(value)]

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
        raise ModelFileError(
            f"not a dsgen model file (field 'schema' is {json.dumps(data.get('schema'))}, expected \"{SCHEMA}\")",
            source=source,
        )
    version = ck.get(data, "schema_version", "")
    if version != SCHEMA_VERSION:
        raise ModelFileError(
            f"incompatible schema_version {json.dumps(version)}: this dsgen {__version__} "
            f"reads schema_version {SCHEMA_VERSION}; retrain with `dsgen train`",
            source=source,
        )
    ck.get(data, "dsgen_version", "")
    anfis = ck.get(data, "anfis", "")
    n = ck.integer(ck.get(anfis, "n_inputs", "anfis"), "anfis.n_inputs", *INPUTS_RANGE)
    counts, rules = _structure(ck, anfis, n)
    weights = _rule_weights(ck, anfis, math.prod(counts) if rules is None else len(rules))
    defuzz, and_method = (
        _choice(ck, anfis, key, default, choices)
        for key, default, choices in (("defuzz", "wtaver", DEFUZZ_METHODS), ("and_method", "prod", AND_METHODS))
    )
    clusters = ck.get(anfis, "clusters", "anfis")
    lo_k, hi_k = NETWORKS_RANGE
    if not isinstance(clusters, list) or not lo_k <= len(clusters) <= hi_k:
        raise ck.fail("anfis.clusters", f"expected a list of {lo_k} to {hi_k} ANFIS")
    connectives = _rule_connectives(ck, anfis, math.prod(counts) if rules is None else len(rules))
    or_method = _choice(ck, anfis, "or_method", "probor", OR_METHODS)
    _check_classifier(ck, anfis, len(clusters))
    params = [
        dataclasses.replace(
            _network(ck, cl, f"anfis.clusters[{k}]", counts, rules, weights, defuzz, and_method),
            connectives=connectives,
            or_method=or_method,
        )
        for k, cl in enumerate(clusters)
    ]
    feats = ck.get(data, "features", "")
    names = ck.get(feats, "names", "features")
    if not isinstance(names, list) or len(names) != n or not all(isinstance(s, str) for s in names):
        raise ck.fail("features.names", f"expected {n} feature names")
    lo = ck.array(ck.get(feats, "norm_lo", "features"), "features.norm_lo", (n,), "norm_bound")
    hi = ck.array(ck.get(feats, "norm_hi", "features"), "features.norm_hi", (n,), "norm_bound")
    for i in range(n):
        if not hi[i] - lo[i] >= MIN_NORM_SPAN:
            raise ck.fail(
                f"features.norm_hi[{i}]",
                f"expected norm_hi - norm_lo >= {_num(MIN_NORM_SPAN)}, got norm_hi "
                f"{_num(hi[i])} with norm_lo {_num(lo[i])}",
            )
    _check_premises(ck, feats)
    params = [_on_unit_axes(p, lo, hi) for p in params]
    planes = ck.get(data, "planes", "")
    if not isinstance(planes, list) or len(planes) != len(params):
        raise ck.fail("planes", f"expected one plane per cluster ({len(params)})")
    for k, pl in enumerate(planes):
        p = f"planes[{k}]"
        ck.array(ck.get(pl, "coefficients", p), f"{p}.coefficients", (3,), "plane_coefficient")
        ck.number(ck.get(pl, "min_thw_s", p), f"{p}.min_thw_s", "headway_s")
    return TrainedModel(
        anfis=tuple(params),
        norm_lo=lo,
        norm_hi=hi,
        planes=tuple(planes),
        data=data,
        file_sha256=file_sha256,
        source=source,
    )


#: Most rules a rule list (``anfis.rules``) may hold.
MAX_RULES: int = 4096

_GBELL_KEYS: tuple[tuple[str, str], ...] = (("a", "mf_width"), ("b", "mf_slope"), ("e", "mf_centre"))


def _structure(ck: _Checker, anfis: dict[str, Any], n: int) -> tuple[tuple[int, ...], np.ndarray | None]:
    """``anfis.n_mfs`` (an integer, or one count per input) and the optional ``anfis.rules``
    (``docs/rules.md``): the MF counts and the rule list (``None``: the grid)."""
    raw = ck.get(anfis, "n_mfs", "anfis")
    has_rules = "rules" in anfis
    lo_m, hi_m = mfs_range(has_rules)
    if isinstance(raw, list):
        if len(raw) != n:
            raise ck.fail("anfis.n_mfs", f"expected an integer or a list of {n} MF counts (one per input)")
        counts = tuple(ck.integer(v, f"anfis.n_mfs[{i}]", lo_m, hi_m) for i, v in enumerate(raw))
    else:
        counts = (ck.integer(raw, "anfis.n_mfs", lo_m, hi_m),) * n
    if not has_rules:
        return counts, None
    rows = anfis["rules"]
    if not isinstance(rows, list) or not 1 <= len(rows) <= MAX_RULES:
        raise ck.fail("anfis.rules", f"expected a list of 1 to {MAX_RULES} rules")
    seen: dict[tuple[int, ...], int] = {}
    for r, row in enumerate(rows):
        p = f"anfis.rules[{r}]"
        if not isinstance(row, list) or len(row) != n:
            raise ck.fail(p, f"expected {n} MF indices (one per input: j = MF j, 0 = unused, -j = NOT MF j)")
        ante = tuple(ck.integer(v, f"{p}[{i}]", -counts[i], counts[i]) for i, v in enumerate(row))
        if not any(ante):
            raise ck.fail(p, "expected a rule that uses at least one input (every index is 0)")
        if ante in seen:
            raise ck.fail(p, f"expected a rule different from every other; rules[{seen[ante]}] is the same")
        seen[ante] = r
    return counts, np.asarray(rows, dtype=np.int64)


def _check_classifier(ck: _Checker, anfis: dict[str, Any], n_networks: int) -> None:
    """The optional ``anfis.classifier``: ``true`` or ``false``, for two or more networks (one
    network is a regressor: nothing to classify)."""
    if "classifier" not in anfis:
        return
    value = anfis["classifier"]
    if not isinstance(value, bool):
        raise ck.fail("anfis.classifier", f"expected true or false, got {json.dumps(value)[:40]}")
    if value and n_networks < 2:
        raise ck.fail("anfis.classifier", "true needs two or more networks (one network is a regressor)")


def _choice(ck: _Checker, anfis: dict[str, Any], key: str, default: str, choices: tuple[str, ...]) -> str:
    """The optional string ``anfis.<key>``, one of *choices* (*default* when absent)."""
    value = anfis.get(key, default)
    if value not in choices:
        raise ck.fail(f"anfis.{key}", f"expected one of {', '.join(choices)}, got {json.dumps(value)[:40]}")
    return value


def _rule_weights(ck: _Checker, anfis: dict[str, Any], n_rules: int) -> np.ndarray | None:
    """The optional ``anfis.rule_weights``: one weight in [0, 1] per rule (``docs/rules.md``)."""
    if "rule_weights" not in anfis:
        return None
    raw = anfis["rule_weights"]
    if not isinstance(raw, list) or len(raw) != n_rules:
        raise ck.fail("anfis.rule_weights", f"expected a list of {n_rules} rule weights (one per rule)")
    return np.asarray([ck.number(v, f"anfis.rule_weights[{r}]", "rule_weight") for r, v in enumerate(raw)])


def _rule_connectives(ck: _Checker, anfis: dict[str, Any], n_rules: int) -> np.ndarray | None:
    """The optional ``anfis.rule_connectives``: one MATLAB connective per rule, 1 (AND) or 2 (OR)
    (``docs/rules.md``); ``None`` (every rule AND) when absent."""
    if "rule_connectives" not in anfis:
        return None
    raw = anfis["rule_connectives"]
    if not isinstance(raw, list) or len(raw) != n_rules:
        raise ck.fail("anfis.rule_connectives", f"expected a list of {n_rules} connectives (1 AND, 2 OR; one per rule)")
    return np.asarray([ck.integer(v, f"anfis.rule_connectives[{r}]", AND, OR) for r, v in enumerate(raw)])


def _network(
    ck: _Checker,
    cl: Any,
    p: str,
    counts: tuple[int, ...],
    rules: np.ndarray | None,
    weights: np.ndarray | None = None,
    defuzz: str = "wtaver",
    and_method: str = "prod",
) -> AnfisParams:
    """``anfis.clusters[k]``: bells ``a, b, e`` or MFs by type ``mfs``; ``c``; optional ``output``."""
    if not isinstance(cl, dict):
        raise ck.fail(p, "expected an object")
    n = len(counts)
    n_rules = math.prod(counts) if rules is None else len(rules)
    c = ck.array(ck.get(cl, "c", p), f"{p}.c", (n_rules,), "consequent")
    # first order (MATLAB linear output MFs): p[r] = [p_r1 .. p_rn] in the inputs' physical units,
    # c the constant terms q_r; kept physical here, moved to the unit axes by _on_unit_axes
    lin = ck.array(cl["p"], f"{p}.p", (n_rules, n), "consequent") if "p" in cl else None
    if "output" in cl:
        _check_output(ck, cl["output"], f"{p}.output")
    if "mfs" not in cl:
        if len(set(counts)) != 1:
            raise ck.fail(f"{p}.mfs", "expected mfs (MFs by type): a, b, e need the same MF count on every input")
        m = counts[0]
        a, b, e = (ck.array(ck.get(cl, key, p), f"{p}.{key}", (n, m), bound) for key, bound in _GBELL_KEYS)
        return AnfisParams(
            a=a, b=b, e=e, c=c, rules=rules, weights=weights, defuzz=defuzz, and_method=and_method, p=lin
        )
    both = [key for key, _ in _GBELL_KEYS if key in cl]
    if both:
        raise ck.fail(f"{p}.{both[0]}", "expected either a, b, e (generalized bells) or mfs (MFs by type), not both")
    rows = cl["mfs"]
    if not isinstance(rows, list) or len(rows) != n:
        raise ck.fail(f"{p}.mfs", f"expected a list of {n} inputs, each a list of its MFs ({list(counts)})")
    mfs = []
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != counts[i]:
            raise ck.fail(f"{p}.mfs[{i}]", f"expected a list of {counts[i]} MFs")
        mfs.append([_unit_mf(ck, mf, f"{p}.mfs[{i}][{j}]") for j, mf in enumerate(row)])
    return dataclasses.replace(AnfisParams.from_mfs(mfs, c, rules, weights, defuzz, and_method), p=lin)


def _on_unit_axes(params: AnfisParams, lo: np.ndarray, hi: np.ndarray) -> AnfisParams:
    """A first-order network read with physical ``q``, ``p`` (:func:`_network`) on the unit axes
    (:func:`dsgen.anfis.params.linear_to_unit`); a zero-order one as it is."""
    if params.p is None:
        return params
    c, p = linear_to_unit(params.c, params.p, lo, hi - lo)
    return dataclasses.replace(params, c=c, p=p)


def _unit_mf(ck: _Checker, mf: Any, p: str) -> UnitMf:
    """One ``{"type", "params"}`` object of ``mfs``, checked by type, role bound and MATLAB's rules."""
    kind = ck.get(mf, "type", p)
    if not isinstance(kind, str) or kind not in MF_TYPES:
        raise ck.fail(f"{p}.type", f"expected one of {list(MF_TYPES)}, got {json.dumps(kind)[:40]}")
    t = MF_TYPES[kind]
    values = ck.get(mf, "params", p)
    if not isinstance(values, list) or len(values) != t.n_params:
        raise ck.fail(f"{p}.params", f"expected {t.n_params} numbers [{' '.join(t.param_names)}] for {kind}")
    checked = tuple(
        ck.number(v, f"{p}.params[{k}]", MF_ROLE_BOUNDS[role]) for k, (v, role) in enumerate(zip(values, t.roles))
    )
    try:
        return UnitMf(kind, checked)
    except MfParamError as exc:
        raise ck.fail(f"{p}.params", exc.bare_message) from None


def _check_output(ck: _Checker, out: Any, p: str) -> None:
    """``output``: ``{"name": non-empty string, "range": [lo, hi]}`` with ``lo < hi``."""
    name = ck.get(out, "name", p)
    if not isinstance(name, str) or not name.strip():
        raise ck.fail(f"{p}.name", "expected a non-empty string")
    lo, hi = ck.array(ck.get(out, "range", p), f"{p}.range", (2,), "output_bound")
    if not lo < hi:
        raise ck.fail(f"{p}.range", f"expected lo < hi, got [{_num(lo)}, {_num(hi)}]")


def _check_premises(ck: _Checker, feats: dict[str, Any]) -> None:
    """``features.premises``: numbers in range that make valid :class:`Premises`, whose THW*
    is ``features.thw_star_s``."""
    thw_star = ck.number(ck.get(feats, "thw_star_s", "features"), "features.thw_star_s", "headway_s")
    premises = ck.get(feats, "premises", "features")
    if not isinstance(premises, dict):
        raise ck.fail("features.premises", "expected an object")
    for key, val in premises.items():
        ck.number(val, f"features.premises.{key}", "premise")
    try:
        parsed = Premises.from_dict(premises)
    except DsgenError as exc:
        raise ck.fail("features.premises", exc.bare_message) from None
    if thw_star != parsed.thw_star_s:
        raise ck.fail(
            "features.thw_star_s", f"expected the premises' thw_star_s {_num(parsed.thw_star_s)}, got {_num(thw_star)}"
        )


def feature_limits(premises: Premises) -> dict[str, tuple[float, str]]:
    """The largest value (and unit) each feature of a segment can take under *premises*:
    THW_RMS is dropped above ``max_thw_rms_s``; TETH counts at most a whole piece of
    ``max_piece_s``, and TITH adds at most THW* per second of it."""
    return {
        "thw_rms": (premises.max_thw_rms_s, "s"),
        "teth": (premises.max_piece_s, "s"),
        "tith": (premises.thw_star_s * premises.max_piece_s, "s^2"),
    }


def driving_style_problem(model: TrainedModel) -> tuple[str, str] | None:
    """Why *model* is not a driving-style model, as ``(field, what is expected)``; ``None`` if it is.

    A driving-style model's inputs are the application's features :data:`FEATURE_NAMES`, in
    this order (the C feature code, the features CSV, the planes and the personalization use
    them by position), and each normalization range starts within the range the feature can
    take under the model's premises (:func:`feature_limits`).
    """
    names = list(model.feature_names)
    if names != list(FEATURE_NAMES):
        return (
            "features.names",
            f"whose inputs are the features {list(FEATURE_NAMES)} in this order; got {names} "
            f"({ANY_KIND_COMMANDS} accept any model)",
        )
    limits = feature_limits(Premises.from_dict(model.premises))
    for i, name in enumerate(FEATURE_NAMES):
        top, unit = limits[name]
        lo = float(model.norm_lo[i])
        if not 0.0 <= lo <= top:
            return (
                f"features.norm_lo[{i}]",
                f"whose normalization starts within the feature's range: expected "
                f"0 <= value <= {_num(top)} ({name} in {unit} under the model's "
                f"premises), got {_num(lo)}",
            )
    return None


def require_driving_style(model: TrainedModel, command: str) -> None:
    """Refuse *model* for *command* unless it is a driving-style model (:func:`driving_style_problem`).

    The one check of the commands that compute the application's features (``classify``,
    ``personalize``, ``emit-c``), called before they do any work.

    Raises:
        ModelFileError: naming the model file, the field and what *command* needs.
    """
    problem = driving_style_problem(model)
    if problem is not None:
        field_path, expected = problem
        raise ModelFileError(
            f"field '{field_path}': {command} needs a driving-style model, {expected}", source=model.source
        )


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
