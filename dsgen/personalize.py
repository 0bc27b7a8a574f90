"""Personalization of the ACC time headway, exactly as the generated C application does it.

:func:`personalize` is the Python twin of the C main loop (``templates/c/src_app.c.j2``):
it replays trips through the streaming steady car-following detector, classifies every
segment with the bit-accurate accelerator reference, and personalizes the THW with the
plane of the winning cluster. :func:`log_text` renders the same classification log as the
C host program writes, so the two can be compared line by line (``dsgen verify --c``).

Semantics (the C's, documented in ``templates/c/src_features.h.j2`` and ``src_app.h.j2``):

* Drives: every trip is one drive; the learning statistics restart with each drive.
* Segments: the premises, stretches, split rule and THW_RMS drop of :mod:`dsgen.features`.
* Float64 order: per chunk of ``P`` samples (``Premises.piece_samples``) the three sums
  ``THW_i**2``, ``[0 <= THW_i <= THW*]`` and ``[..] * (THW* - THW_i)`` are accumulated
  sequentially in time order starting from 0.0 (here: ``np.cumsum`` along rows, which is
  sequential); a segment is one chunk, except the last of a stretch, which is its first chunk
  plus the remainder (each sum ``chunk + remainder``). Then ``THW_RMS = sqrt(s1 / n)``,
  ``TETH = tau * s2``, ``TITH = tau * s3``. The features therefore equal
  :func:`dsgen.features.extract_features`'s to rounding (1e-9 relative is checked) and the
  C's bit for bit.
* Classification: :func:`dsgen.reference.normalize`, :func:`~dsgen.reference.quantize_inputs`,
  :func:`~dsgen.reference.accelerator`.
* Personalization: a valid classification (at least one core with ``D != 0``) adds the
  segment's raw THW_RMS and normalized TITH to sequential sums; ``thw_s`` is
  ``max(min_thw_s, (p0 + p1 * mean_thw) + p2 * mean_tith)`` of the winning cluster's plane;
  from the ``learning_segments``-th valid classification of a drive on, each value is sent.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from dsgen import reference
from dsgen.data.schema import Trips
from dsgen.errors import DsgenError
from dsgen.features import FEATURE_CSV_COLUMNS, FEATURE_NAMES, Premises, find_stretches, split_stretches
from dsgen.io_util import atomic_write_text
from dsgen.model_file import TrainedModel, require_driving_style
from dsgen.quantized.design import DesignSpec

#: Default number of valid classifications of a drive before the first THW is sent.
DEFAULT_LEARNING_SEGMENTS: int = 3
#: Accepted ``learning_segments`` (here, in the C application's options and on the CLI).
LEARNING_SEGMENTS_RANGE: tuple[int, int] = (1, 1_000_000)
#: printf/format spec of every float column of the log (17 significant digits round-trip).
LOG_FLOAT_FORMAT: str = ".17g"
#: The status of a successful classification (``XST_SUCCESS``).
STATUS_OK: int = 0

#: Column kinds of the log, in order. ``per`` says whether the kind repeats per feature
#: (``"feature"``), per core (``"core"``) or appears once (``None``); ``type`` is the format.
_LOG_KINDS: tuple[tuple[str, str | None, str], ...] = (
    ("trip_id", None, "str"),
    ("segment", None, "int"),
    ("start_s", None, "float"),
    ("n_samples", None, "int"),
    ("raw", "feature", "float"),
    ("norm", "feature", "float"),
    ("code", "feature", "int"),
    ("y", "core", "int"),
    ("dz", None, "int"),
    ("class", None, "int"),
    ("status", None, "int"),
    ("n_learned", None, "int"),
    ("thw_rms_mean_s", None, "float"),
    ("tith_n_mean", None, "float"),
    ("thw_s", None, "float"),
    ("sent", None, "int"),
)


@dataclass(frozen=True)
class LogColumn:
    """One column of the classification log: ``kind`` (see :data:`_LOG_KINDS`), ``index``
    (feature or core number for repeated kinds, else 0), ``type`` ``"str"``/``"int"``/``"float"``."""

    name: str
    kind: str
    index: int
    type: str


def log_columns(n_features: int = len(FEATURE_NAMES), n_cores: int = 3) -> tuple[LogColumn, ...]:
    """The log's columns for *n_features* features and *n_cores* clusters.

    Feature columns use the names of the features CSV (``thw_rms_s``, ``thw_rms_n``, ...) and
    ``q_<feature>`` for the input codes; ``y<k>`` is the output of cluster ``k`` (OUTPUT_{k-1}).
    """
    if n_features != len(FEATURE_NAMES):
        raise DsgenError(
            f"the application computes the {len(FEATURE_NAMES)} features {FEATURE_NAMES}, "
            f"the model has {n_features} inputs"
        )
    raw_names = FEATURE_CSV_COLUMNS[4 : 4 + n_features]
    norm_names = FEATURE_CSV_COLUMNS[4 + n_features : 4 + 2 * n_features]
    cols: list[LogColumn] = []
    for kind, per, typ in _LOG_KINDS:
        if per == "feature":
            names = {"raw": raw_names, "norm": norm_names, "code": tuple(f"q_{f}" for f in FEATURE_NAMES)}[kind]
            cols += [LogColumn(names[i], kind, i, typ) for i in range(n_features)]
        elif per == "core":
            cols += [LogColumn(f"y{k + 1}", kind, k, typ) for k in range(n_cores)]
        else:
            cols.append(LogColumn(kind, kind, 0, typ))
    return tuple(cols)


@dataclass(frozen=True, eq=False)
class Classification:
    """One row of the log (the fields of the C ``dsgen_classification_t``)."""

    trip_id: str
    drive: int
    segment: int
    start_s: float
    n_samples: int
    raw: tuple[float, ...]
    norm: tuple[float, ...]
    code: tuple[int, ...]
    y: tuple[int, ...]
    dz: int
    cls: int
    status: int
    n_learned: int
    thw_rms_mean_s: float
    tith_n_mean: float
    thw_s: float
    sent: int

    def value(self, col: LogColumn) -> Any:
        """The value of column *col*."""
        if col.kind in ("raw", "norm", "code", "y"):
            return getattr(self, col.kind)[col.index]
        return getattr(self, {"class": "cls", "dz": "dz"}.get(col.kind, col.kind))


@dataclass(frozen=True, eq=False)
class PersonalizeResult:
    """Every classification of a replay, and per drive the THW in force at its end."""

    rows: tuple[Classification, ...]
    columns: tuple[LogColumn, ...]
    n_drives: int
    final_thw_s: tuple[float, ...]
    n_sent: int

    def log_text(self) -> str:
        """The log as CSV text (header + one line per classification)."""
        return log_text(self.columns, self.rows)


def format_value(value: Any, typ: str) -> str:
    """A log cell: floats with :data:`LOG_FLOAT_FORMAT` (C ``%.17g``), ints in decimal."""
    if typ == "float":
        return format(float(value), LOG_FLOAT_FORMAT)
    if typ == "int":
        return str(int(value))
    return str(value)


def log_text(columns: Sequence[LogColumn], rows: Sequence[Classification]) -> str:
    """CSV text of the log: the header of *columns*, then one line per row."""
    lines = [",".join(c.name for c in columns)]
    for r in rows:
        lines.append(",".join(format_value(r.value(c), c.type) for c in columns))
    return "\n".join(lines) + "\n"


def plane_thw(plane: dict[str, Any], thw_rms_mean_s: float, tith_n_mean: float) -> float:
    """``max(min_thw_s, (p0 + p1 * thw) + p2 * tith)`` in float64, in the C's order.

    Same value as :meth:`dsgen.anfis.planes.Plane.evaluate` for finite inputs.
    """
    p0, p1, p2 = (float(v) for v in plane["coefficients"])
    floor = float(plane["min_thw_s"])
    thw = p0 + p1 * thw_rms_mean_s + p2 * tith_n_mean
    return thw if thw >= floor else floor


def premises_of(model: TrainedModel) -> Premises:
    """The model's premises (the ones its features were extracted with)."""
    return Premises.from_dict(model.premises, source="model features.premises")


def _sequential_sums(terms: np.ndarray, starts: np.ndarray, lengths: np.ndarray, width: int) -> np.ndarray:
    """Sequential float64 sums of ``terms[s:s+l]`` for each chunk (rows ``(k, 3)``), in time order."""
    if len(starts) == 0:
        return np.zeros((0, terms.shape[1]))
    offs = np.arange(width)
    idx = starts[:, None] + offs[None, :]
    valid = offs[None, :] < lengths[:, None]
    idx = np.where(valid, idx, 0)
    vals = np.where(valid[:, :, None], terms[idx], 0.0)  # (k, width, 3); padding adds +0.0
    return np.cumsum(vals, axis=1)[:, -1, :]


def stream_segments(trips: Trips, premises: Premises) -> tuple[np.ndarray, np.ndarray]:
    """Segments and raw features as the streaming C code computes them.

    Returns ``(segments, raw)``: ``(N, 4)`` int64 ``[trip, start, stop, stretch]`` (the rows of
    :func:`dsgen.features.split_stretches` that survive the THW_RMS drop) and ``(N, 3)`` float64
    ``[THW_RMS, TETH, TITH]`` summed in the C's order (see the module doc).
    """
    pieces = split_stretches(find_stretches(trips, premises), premises)
    big_p = premises.piece_samples
    # inf or NaN (no target, standstill, a tiny speed) only outside pieces, zeroed below
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        thw = trips.range_m / trips.speed_mps
        thw2 = thw * thw
    star = premises.thw_star_s
    below = (thw >= 0.0) & (thw <= star)
    terms = np.stack([thw2, below.astype(np.float64), np.where(below, star - thw, 0.0)], axis=1)
    terms = np.where(np.isfinite(terms), terms, 0.0)  # samples outside pieces only
    start, stop = pieces[:, 1], pieces[:, 2]
    head = _sequential_sums(terms, start, np.minimum(stop - start, big_p), big_p)
    tail_len = np.maximum(stop - start - big_p, 0)
    tail = _sequential_sums(terms, start + big_p, tail_len, max(big_p - 1, 1))
    # non-last pieces have no tail; the last one merges held + partial (partial may be empty: + 0.0)
    is_last = np.ones(len(pieces), dtype=bool)
    if len(pieces) > 1:
        is_last[:-1] = pieces[1:, 3] != pieces[:-1, 3]
    sums = np.where(is_last[:, None], head + tail, head)
    n = (stop - start).astype(np.float64)
    tau = premises.sample_period_s
    raw = np.empty((len(pieces), 3))
    raw[:, 0] = np.sqrt(sums[:, 0] / n)
    raw[:, 1] = tau * sums[:, 1]
    raw[:, 2] = tau * sums[:, 2]
    keep = raw[:, 0] <= premises.max_thw_rms_s
    return pieces[keep], raw[keep]


def personalize(
    trips: Trips,
    model: TrainedModel,
    spec: DesignSpec | None = None,
    *,
    learning_segments: int = DEFAULT_LEARNING_SEGMENTS,
) -> PersonalizeResult:
    """Replay *trips* through the application's semantics (module doc) with *model*.

    Args:
        trips: the trips; each one is a drive.
        model: the trained model (premises, planes; and the spec if *spec* is None).
        spec: the design spec of the accelerator (default: :func:`dsgen.quantized.build.spec_from_model`).
        learning_segments: valid classifications of a drive before the first THW is sent.

    Raises:
        DsgenError: a bad option, or a spec of another shape than the model.
        ModelFileError: not a driving-style model (:func:`~dsgen.model_file.require_driving_style`).
    """
    lo, hi = LEARNING_SEGMENTS_RANGE
    if (
        isinstance(learning_segments, bool)
        or not isinstance(learning_segments, int)
        or not lo <= learning_segments <= hi
    ):
        raise DsgenError(f"learning_segments must be an integer in {lo}..{hi}, got {learning_segments!r}")
    require_driving_style(model, "personalize")
    if spec is None:
        from dsgen.quantized.build import spec_from_model

        spec = spec_from_model(model)
    if spec.n_cores != model.n_clusters or spec.n_inputs != model.n_inputs:
        raise DsgenError(
            f"the spec has {spec.n_inputs} inputs x {spec.n_cores} cores, the model "
            f"{model.n_inputs} x {model.n_clusters}"
        )
    premises = premises_of(model)
    columns = log_columns(spec.n_inputs, spec.n_cores)
    segs, raw = stream_segments(trips, premises)
    if len(segs):
        norm = reference.normalize(spec, raw)
        codes = reference.quantize_inputs(spec, norm)
        trace = reference.accelerator(spec, codes)
    all_dz = (1 << spec.n_cores) - 1
    rows: list[Classification] = []
    final: list[float] = []
    n_sent = 0
    j = 0
    for trip in range(trips.n_trips):
        seg_no, n_learned, s_thw, s_tith, thw_s = 0, 0, 0.0, 0.0, 0.0
        while j < len(segs) and segs[j, 0] == trip:
            dz = int(sum(1 << k for k in range(spec.n_cores) if trace.dz[j, k]))
            # no CLASS register (a regressor's outputs): the driver's class is 1, plane 1
            cls = int(trace.cls[j]) if spec.regmap.has("CLASS") else 1
            sent = 0
            if dz != all_dz:
                n_learned += 1
                s_thw += float(raw[j, 0])
                s_tith += float(norm[j, FEATURE_NAMES.index("tith")])
                thw_s = plane_thw(model.planes[cls - 1], s_thw / n_learned, s_tith / n_learned)
                if n_learned >= learning_segments:
                    sent = 1
                    n_sent += 1
            rows.append(
                Classification(
                    trip_id=trips.trip_names[trip],
                    drive=trip,
                    segment=seg_no,
                    start_s=float(trips.time_s[segs[j, 1]]),
                    n_samples=int(segs[j, 2] - segs[j, 1]),
                    raw=tuple(float(v) for v in raw[j]),
                    norm=tuple(float(v) for v in norm[j]),
                    code=tuple(int(v) for v in codes[j]),
                    y=tuple(int(v) for v in trace.y[j]),
                    dz=dz,
                    cls=cls,
                    status=STATUS_OK,
                    n_learned=n_learned,
                    thw_rms_mean_s=s_thw / n_learned if n_learned else 0.0,
                    tith_n_mean=s_tith / n_learned if n_learned else 0.0,
                    thw_s=thw_s,
                    sent=sent,
                )
            )
            seg_no += 1
            j += 1
        final.append(thw_s)
    return PersonalizeResult(
        rows=tuple(rows), columns=columns, n_drives=trips.n_trips, final_thw_s=tuple(final), n_sent=n_sent
    )


def write_log(result: PersonalizeResult, path: str | os.PathLike[str]) -> None:
    """Write the classification log of *result* to *path* (atomically)."""
    atomic_write_text(path, result.log_text())


def parse_log(text: str, *, source: str = "<log>") -> tuple[list[str], list[list[str]]]:
    """Split a log's CSV text into its header and rows (fields as strings)."""
    lines = text.splitlines()
    if not lines:
        raise DsgenError("empty classification log", source=source)
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    for i, r in enumerate(rows, start=2):
        if len(r) != len(header):
            raise DsgenError(f"has {len(r)} fields, the header has {len(header)}", source=source, line=i)
    return header, rows


def compare_logs(expected: str, actual: str, *, rel_tol: float = 1e-9, source: str = "<C log>") -> dict[str, Any]:
    """Compare two classification logs: segments exactly, raw and normalized features to
    *rel_tol* relative, every other column exactly.

    Returns ``{"segments": N expected, "actual_segments": N actual, "mismatches": rows that
    differ (a missing or extra row counts), "identical": byte-identical texts,
    "first_mismatch": {line, column, expected, actual} or None}``.
    """
    h_e, r_e = parse_log(expected, source="<expected log>")
    h_a, r_a = parse_log(actual, source=source)
    if h_e != h_a:
        raise DsgenError(f"log header differs: expected {','.join(h_e)}, got {','.join(h_a)}", source=source, line=1)
    tol_cols = {i for i, name in enumerate(h_e) if name in FEATURE_CSV_COLUMNS[4:10]}
    mismatches = abs(len(r_e) - len(r_a))
    first: dict[str, Any] | None = None
    if len(r_e) != len(r_a):
        first = {
            "line": min(len(r_e), len(r_a)) + 2,
            "column": None,
            "expected": f"{len(r_e)} rows",
            "actual": f"{len(r_a)} rows",
        }
    for n, (a, b) in enumerate(zip(r_e, r_a), start=2):
        bad = None
        for i, (x, y) in enumerate(zip(a, b)):
            if x == y:
                continue
            if i in tol_cols:
                fx, fy = float(x), float(y)
                if math.isclose(fx, fy, rel_tol=rel_tol, abs_tol=0.0):
                    continue
            bad = i
            break
        if bad is not None:
            mismatches += 1
            if first is None or first["line"] > n:
                first = {"line": n, "column": h_e[bad], "expected": a[bad], "actual": b[bad]}
    return {
        "segments": len(r_e),
        "actual_segments": len(r_a),
        "mismatches": mismatches,
        "identical": expected == actual,
        "first_mismatch": first,
    }
