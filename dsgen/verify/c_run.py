"""Running the emitted C host programs and checking them against the Python reference.

Three checks, each bit-exact, make up the ``c`` section of the ``dsgen verify`` report
(:func:`verify_c`):

* vectors: the VHDL test vectors (:func:`dsgen.verify.vectors.make_vectors`) through the C
  driver path (``<lower>_vectors``: FEATURE writes, start, STATUS polling, OUTPUT/CLASS/dz
  reads over the mock AXI layer) and the C model's N and D, against
  :func:`dsgen.reference.accelerator`;
* exhaustive: all ``2**(n Wx)`` code vectors (``<lower>_sweep``, per-block digests of y, class
  and dz, see ``templates/c/host_sweep.c.j2``) against the same digests of the reference,
  computed block by block by :class:`dsgen.reference.GridEvaluator` (:func:`reference_block`);
  blocks that differ are dumped code by code to count the mismatching vectors;
* trip replay: the C application (``<lower>_host``) on canonical trip CSV, its classification
  log against :func:`dsgen.personalize.personalize`'s (same segments; features to 1e-9
  relative; codes, outputs, classes, THW exactly), and the streaming features against
  :func:`dsgen.features.extract_features`.

Fault cases (:func:`fault_checks`): a wrong SPEC_HASH is refused at init, a stuck busy bit
gives ``XST_TIMEOUT`` (never a hang), forced D = 0 gives y = 0 with the dz flags.
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from dsgen import reference
from dsgen.data.csv_io import parse_trips_csv, trips_to_csv_bytes
from dsgen.data.schema import Trips
from dsgen.emit.c import TARGET_ELF, TARGET_LIB, emitted_files, host_program, options_from_info, read_emit_info
from dsgen.emit.c_decls import DIGEST, LOWER, XSTATUS
from dsgen.emit.manifest import check_manifest
from dsgen.errors import DsgenError, ToolError, VerificationError
from dsgen.io_util import atomic_write_bytes
from dsgen.model_file import TrainedModel
from dsgen.personalize import compare_logs, personalize, premises_of
from dsgen.progress import ProgressFn, silent
from dsgen.quantized.design import DesignSpec
from dsgen.reference import MAX_SWEEP_BITS, GridEvaluator, check_sweep_fits, sweep_fits
from dsgen.verify.c_report import CReport
from dsgen.verify.integrity import Finding, check_c_tables, compare_with_render

#: Mismatching sweep blocks dumped code by code (beyond: only the block count is exact).
MAX_DUMPED_BLOCKS: int = 8
#: Seconds before a host program is considered hung.
RUN_TIMEOUT_S: float = 600.0
#: Relative tolerance of the features against the vectorized pipeline.
FEATURE_REL_TOL: float = 1e-9
_U64 = np.uint64


def _run(
    cmd: Sequence[str], *, stdin: str | None = None, timeout: float = RUN_TIMEOUT_S
) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(list(cmd), input=stdin, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise ToolError(f"{cmd[0]} not found: build the host programs first (make host)") from None
    except subprocess.TimeoutExpired:
        raise VerificationError(f"{Path(cmd[0]).name} did not finish within {timeout:g} s (a hang)") from None


#: Runs host program *name* with *args* and *stdin*: the built program over the mock AXI layer
#: (:func:`mock_runner`), or the co-simulation (:func:`dsgen.verify.cosim.runner`).
HostRunner = Callable[[str, Sequence[str], "str | None"], subprocess.CompletedProcess]


def mock_runner(c_dir: str | os.PathLike[str]) -> HostRunner:
    """The :data:`HostRunner` of *c_dir*'s host programs (after ``make host``)."""
    return lambda name, args, stdin: _run([str(host_program(c_dir, name)), *args], stdin=stdin)


# ---------------------------------------------------------------------------- vectors
@dataclass(frozen=True, eq=False)
class VectorRun:
    """Output of the C vector runner: per vector the driver's status, class, dz mask, polls,
    outputs ``y (N, K)`` and the model's ``n``, ``d`` ``(N, K)``."""

    status: np.ndarray
    cls: np.ndarray
    dz: np.ndarray
    polls: np.ndarray
    y: np.ndarray
    n: np.ndarray
    d: np.ndarray


def run_vectors(
    c_dir: str | os.PathLike[str] | None,
    spec: DesignSpec,
    codes: np.ndarray,
    *,
    faults: Sequence[str] = (),
    runner: HostRunner | None = None,
) -> VectorRun:
    """Run *codes* ``(N, n)`` through ``<lower>_vectors`` (with mock fault flags *faults*) of
    *c_dir*, or through *runner*."""
    codes = np.asarray(codes, dtype=np.int64).reshape(-1, spec.n_inputs)
    text = "".join(" ".join(str(int(v)) for v in row) + "\n" for row in codes)
    run = runner if runner is not None else mock_runner(str(c_dir))
    proc = run(f"{LOWER}_vectors", list(faults), text)
    if proc.returncode != 0:
        raise VerificationError(f"{LOWER}_vectors exit {proc.returncode}: {proc.stderr.strip()}")
    K = spec.n_cores
    rows = [ln.split() for ln in proc.stdout.splitlines() if ln.strip()]
    if len(rows) != len(codes) or any(len(r) != 4 + 3 * K for r in rows):
        raise VerificationError(
            f"{LOWER}_vectors printed {len(rows)} lines for {len(codes)} vectors (or malformed lines)"
        )
    a = np.array(rows, dtype=np.int64).reshape(len(codes), 4 + 3 * K)
    nd = a[:, 4 + K :].reshape(-1, K, 2)
    return VectorRun(
        status=a[:, 0], cls=a[:, 1], dz=a[:, 2], polls=a[:, 3], y=a[:, 4 : 4 + K], n=nd[:, :, 0], d=nd[:, :, 1]
    )


def dz_mask(dz: np.ndarray) -> np.ndarray:
    """Bool ``(N, K)`` dz flags -> the STATUS dz field (bit k = core k)."""
    dz = np.asarray(dz, dtype=np.int64)
    return (dz << np.arange(dz.shape[1], dtype=np.int64)[None, :]).sum(axis=1)


def driver_class(spec: DesignSpec, cls: np.ndarray) -> np.ndarray:
    """The driver's ``Result.Class`` for the accelerator's classes *cls*: the CLASS register where
    the map has one, else 1 (one core, or a regressor's outputs: the hardware's argmax is not mapped)."""
    cls = np.asarray(cls, dtype=np.int64)
    return cls if spec.regmap.has("CLASS") else np.ones_like(cls)


def check_vectors(
    spec: DesignSpec, codes: np.ndarray, run: VectorRun, expected: reference.AcceleratorTrace | None = None
) -> dict[str, Any]:
    """Compare a :class:`VectorRun` with the reference: ``{vectors, mismatches, first_mismatch}``.

    ``first_mismatch`` names the first stage that differs (``status``, ``N``, ``D``, ``y``,
    ``dz``, ``class``), the vector's codes, the expected and the actual values.
    """
    codes = np.asarray(codes, dtype=np.int64)
    exp = expected if expected is not None else reference.accelerator(spec, codes)
    n_exp = np.stack([t.n for t in exp.cores], axis=1)
    d_exp = np.stack([t.d for t in exp.cores], axis=1)
    dz_exp = dz_mask(exp.dz)
    checks = [
        ("status", run.status[:, None], np.full((len(codes), 1), XSTATUS["XST_SUCCESS"])),
        ("N", run.n, n_exp),
        ("D", run.d, d_exp),
        ("y", run.y, exp.y),
        ("dz", run.dz[:, None], dz_exp[:, None]),
        ("class", run.cls[:, None], driver_class(spec, exp.cls)[:, None]),
    ]
    bad = np.zeros(len(codes), dtype=bool)
    for _, got, want in checks:
        bad |= np.any(got != want, axis=1)
    first = None
    if bad.any():
        v = int(np.argmax(bad))
        for stage, got, want in checks:
            if np.any(got[v] != want[v]):
                first = {
                    "vector": v,
                    "codes": codes[v].tolist(),
                    "stage": stage,
                    "expected": want[v].tolist(),
                    "actual": got[v].tolist(),
                }
                break
    return {
        "vectors": int(len(codes)),
        "mismatches": int(bad.sum()),
        "first_mismatch": first,
        "max_polls": int(run.polls.max()) if len(codes) else 0,
    }


# ---------------------------------------------------------------------------- exhaustive sweep
def _mix(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> _U64(DIGEST.s1))) * _U64(DIGEST.m1)
    z = (z ^ (z >> _U64(DIGEST.s2))) * _U64(DIGEST.m2)
    return z ^ (z >> _U64(DIGEST.s3))


def code_digests(index: np.ndarray, y: np.ndarray, cls: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """Per code vector the digest word of ``templates/c/host_sweep.c.j2`` (uint64 ``(N,)``).

    *index* ``(N,)`` code-vector numbers, *y* ``(N, K)``, *cls* ``(N,)``, *dz* ``(N,)`` masks.
    """
    with np.errstate(over="ignore"):
        h = _mix(_U64(DIGEST.seed) ^ np.asarray(index, dtype=np.uint64))
        for k in range(y.shape[1]):
            h = _mix(h ^ (np.asarray(y[:, k], dtype=np.int64) & 0xFFFFFFFF).astype(np.uint64))
        h = _mix(h ^ np.asarray(cls, dtype=np.uint64))
        h = _mix(h ^ np.asarray(dz, dtype=np.uint64))
    return h


def reference_block(grid: GridEvaluator, prefix: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(y (B, K), cls (B,), dz mask (B,))`` of the reference for the grid block of *prefix*
    (:meth:`dsgen.reference.GridEvaluator.block`: every code vector that starts with the codes
    *prefix*, the last inputs enumerated in index order, last input fastest)."""
    blk = grid.block(prefix)
    return blk.y.T, blk.cls, dz_mask(blk.dz.T)


def _parse_sweep(text: str) -> tuple[list[int], int, int]:
    blocks: list[int] = []
    total = None
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "block":
            if int(parts[1]) != len(blocks):
                raise VerificationError(f"{LOWER}_sweep: block {parts[1]} out of order")
            blocks.append(int(parts[2], 16))
        elif len(parts) == 3 and parts[0] == "total":
            total = (int(parts[1]), int(parts[2], 16))
    if total is None:
        raise VerificationError(f"{LOWER}_sweep printed no total line")
    return blocks, total[0], total[1]


def exhaustive(c_dir: str | os.PathLike[str], spec: DesignSpec, *, progress: ProgressFn = silent) -> dict[str, Any]:
    """All ``2**(n Wx)`` code vectors: the C model against the reference (module doc).

    Returns ``{codes, blocks, mismatched_blocks, mismatches, mismatches_exact, digest,
    first_mismatch}``; ``mismatches`` is exact when ``mismatches_exact`` (at most
    :data:`MAX_DUMPED_BLOCKS` blocks differ), else a lower bound.
    """
    check_sweep_fits(spec)
    bits = spec.n_inputs * spec.input_bits
    grid = GridEvaluator(spec)
    n_prefix, block_size = grid.n_prefix, grid.block_size
    block_bits = grid.inner * spec.input_bits
    exe = str(host_program(c_dir, f"{LOWER}_sweep"))
    progress(f"exhaustive: C sweep of {1 << bits} code vectors started (blocks of 2**{block_bits})")
    try:
        proc = subprocess.Popen(
            [exe, "--block-bits", str(block_bits)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
    except FileNotFoundError:
        raise ToolError(f"{exe} not found: build the host programs first (make host)") from None
    try:
        prefixes = list(grid.prefixes())
        ref_blocks: list[int] = []
        for b, prefix in enumerate(prefixes):
            y, cls, dz = reference_block(grid, prefix)
            if b == 0:  # the grid evaluation is the reference's: check a sample of the first block
                sample = np.unique(np.linspace(0, block_size - 1, min(block_size, 257)).astype(np.int64))
                tr = reference.accelerator(spec, grid.codes(prefix, sample), check=False)
                if not (
                    np.array_equal(tr.y, y[sample])
                    and np.array_equal(tr.cls, cls[sample])
                    and np.array_equal(dz_mask(tr.dz), dz[sample])
                ):
                    raise DsgenError("internal error: the vectorized sweep disagrees with reference.accelerator")
            index = np.arange(b * block_size, (b + 1) * block_size, dtype=np.uint64)
            with np.errstate(over="ignore"):
                ref_blocks.append(int(code_digests(index, y, cls, dz).sum(dtype=np.uint64)))
            if n_prefix and b % 64 == 63:
                progress(f"exhaustive: reference {b + 1}/{len(prefixes)} blocks")
        out, err = proc.communicate(timeout=RUN_TIMEOUT_S)
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    if proc.returncode != 0:
        raise VerificationError(f"{LOWER}_sweep exit {proc.returncode}: {err.strip()}")
    c_blocks, total, c_digest = _parse_sweep(out)
    if total != 1 << bits or len(c_blocks) != len(ref_blocks):
        raise VerificationError(
            f"{LOWER}_sweep covered {total} codes in {len(c_blocks)} blocks, expected {1 << bits} in {len(ref_blocks)}"
        )
    bad = [b for b, (x, r) in enumerate(zip(c_blocks, ref_blocks)) if x != r]
    mismatches = len(bad)  # at least one per bad block
    first = None
    exact = len(bad) <= MAX_DUMPED_BLOCKS
    if bad:
        mismatches = 0 if exact else len(bad)
        for b in bad[:MAX_DUMPED_BLOCKS]:
            dump = _run([exe, "--dump", str(b * block_size), str(block_size)])
            got = np.array([ln.split() for ln in dump.stdout.splitlines()], dtype=np.int64)
            y, cls, dz = reference_block(grid, prefixes[b])
            want = np.column_stack([np.arange(b * block_size, (b + 1) * block_size), y, cls, dz])
            diff = np.any(got != want, axis=1) if got.shape == want.shape else np.ones(block_size, dtype=bool)
            if exact:
                mismatches += int(diff.sum())
            if first is None and diff.any():
                j = int(np.argmax(diff))
                first = {
                    "index": int(want[j, 0]),
                    "expected": want[j, 1:].tolist(),
                    "actual": got[j, 1:].tolist() if got.shape == want.shape else None,
                }
    with np.errstate(over="ignore"):
        ref_total = int(np.array(ref_blocks, dtype=np.uint64).sum(dtype=np.uint64))
    progress(f"exhaustive: {1 << bits} code vectors, {mismatches} mismatches")
    return {
        "codes": 1 << bits,
        "blocks": len(ref_blocks),
        "mismatched_blocks": len(bad),
        "mismatches": mismatches,
        "mismatches_exact": exact,
        "digest": f"{ref_total:016x}",
        "c_digest": f"{c_digest:016x}",
        "first_mismatch": first,
    }


# ---------------------------------------------------------------------------- trip replay
def canonical_trips(trips: Trips, *, canonical: bool = False) -> tuple[bytes, Trips]:
    """The canonical CSV bytes of *trips* and the trips parsed back from them (what C reads).

    *canonical*: the caller guarantees *trips* were parsed from a canonical CSV (as
    :func:`dsgen.pipeline.default_trips` does), so the parse would give them back; it is skipped.
    """
    data = trips_to_csv_bytes(trips)
    return data, trips if canonical else parse_trips_csv(data.decode("utf-8"), source=trips.source)


def run_host_app(
    c_dir: str | os.PathLike[str],
    trips_csv: str | os.PathLike[str],
    log_path: str | os.PathLike[str],
    *,
    faults: Sequence[str] = (),
    runner: HostRunner | None = None,
) -> subprocess.CompletedProcess:
    """Run ``<lower>_host --trips TRIPS --log LOG [faults]`` (of *c_dir*, or through *runner*)."""
    run = runner if runner is not None else mock_runner(c_dir)
    return run(f"{LOWER}_host", ["--trips", str(trips_csv), "--log", str(log_path), *faults], None)


def pipeline_feature_check(trips: Trips, model: TrainedModel) -> dict[str, Any]:
    """The streaming features of :func:`dsgen.personalize.stream_segments` against
    :func:`dsgen.features.extract_features`: ``{segments, same_segments, max_rel_err}``."""
    from dsgen.features import extract_features
    from dsgen.personalize import stream_segments

    premises = premises_of(model)
    segs, raw = stream_segments(trips, premises)
    try:
        table = extract_features(trips, premises)
        ref_segs = table.segments if table.segments is not None else np.zeros((0, 4), dtype=np.int64)
        ref_raw = table.raw
    except DsgenError:
        ref_segs, ref_raw = np.zeros((0, 4), dtype=np.int64), np.zeros((0, 3))
    same = segs.shape == ref_segs.shape and bool(np.array_equal(segs, ref_segs))
    err = None  # not comparable when the segments differ
    if same:
        denom = np.maximum(np.abs(ref_raw), np.finfo(float).tiny)
        err = float(np.max(np.where(raw == ref_raw, 0.0, np.abs(raw - ref_raw) / denom))) if len(raw) else 0.0
    return {"segments": int(len(ref_segs)), "same_segments": same, "max_rel_err": err}


def trip_replay(
    c_dir: str | os.PathLike[str],
    spec: DesignSpec,
    model: TrainedModel,
    trips: Trips,
    *,
    work: str | os.PathLike[str] | None = None,
    canonical: bool = False,
    progress: ProgressFn = silent,
    runner: HostRunner | None = None,
) -> dict[str, Any]:
    """The C application on *trips* (through *runner*, default the mock build) against :func:`dsgen.personalize.personalize` (with the
    ``learning_segments`` the folder was emitted with). Returns ``{trip_segments,
    trip_mismatches, identical, first_mismatch, pipeline}``; ``trip_mismatches`` counts log rows
    that differ plus 1 if the streaming features disagree with the pipeline's (segments, or a
    relative error above :data:`FEATURE_REL_TOL`). *canonical*: see :func:`canonical_trips`.
    """
    info = check_emitted_from(c_dir, spec, model)
    if not info["with_app"]:
        raise DsgenError(f"{c_dir}: emitted without a model (accelerator only): no application to replay")
    learning_segments = int(info["options"]["learning_segments"])
    work_dir = Path(work) if work is not None else Path(c_dir) / "build" / "replay"
    work_dir.mkdir(parents=True, exist_ok=True)
    data, parsed = canonical_trips(trips, canonical=canonical)
    csv_path = work_dir / "trips.csv"
    log_path = work_dir / "c_log.csv"
    atomic_write_bytes(csv_path, data)
    progress(f"trip replay: {parsed.n_trips} trips, {parsed.n_samples} samples through {LOWER}_host")
    proc = run_host_app(c_dir, csv_path, log_path, runner=runner)
    if proc.returncode != 0:
        raise VerificationError(f"{LOWER}_host exit {proc.returncode}: {proc.stderr.strip()}")
    expected = personalize(parsed, model, spec, learning_segments=learning_segments)
    exp_text = expected.log_text()
    atomic_write_bytes(work_dir / "py_log.csv", exp_text.encode("utf-8"))
    cmp = compare_logs(exp_text, log_path.read_text(encoding="utf-8"), rel_tol=FEATURE_REL_TOL, source=str(log_path))
    pipe = pipeline_feature_check(parsed, model)
    pipe_ok = pipe["same_segments"] and pipe["max_rel_err"] <= FEATURE_REL_TOL
    progress(
        f"trip replay: {cmp['segments']} segments, {cmp['mismatches']} log mismatches; pipeline features "
        f"{'agree' if pipe_ok else 'DISAGREE'} (max rel err {pipe['max_rel_err']})"
    )
    return {
        "trip_segments": cmp["segments"],
        "trip_mismatches": cmp["mismatches"] + (0 if pipe_ok else 1),
        "identical": cmp["identical"],
        "first_mismatch": cmp["first_mismatch"],
        "pipeline": pipe,
        "thw_sent": expected.n_sent,
        "drives": expected.n_drives,
    }


def check_emitted_from(c_dir: str | os.PathLike[str], spec: DesignSpec, model: TrainedModel | None) -> dict[str, Any]:
    """The folder's emit info; :class:`VerificationError` if it was emitted from another spec or model."""
    info = read_emit_info(c_dir)
    if info.get("spec_hash") != spec.spec_hash:
        raise VerificationError(
            f"{c_dir} was emitted from spec {str(info.get('spec_hash'))[:12]}..., not from this "
            f"spec {spec.spec_hash[:12]}... (emit it again with `dsgen emit-c`)"
        )
    if (
        model is not None
        and info.get("model_sha256")
        and model.file_sha256
        and info["model_sha256"] != model.file_sha256
    ):
        raise VerificationError(f"{c_dir} was emitted from another model file ({info['model_sha256'][:12]}...)")
    return info


# ---------------------------------------------------------------------------- faults
def _init_refused(exe: str, flag: str, text: str, status: str) -> bool:
    p = _run([exe, flag], stdin=text)
    return p.returncode == 1 and f"status {XSTATUS[status]}" in p.stderr and not p.stdout.strip()


def _selftest_fails(exe: str, flags: Sequence[str], status: str) -> bool:
    p = _run([exe, "--selftest", *flags], stdin="")
    return p.returncode == 1 and f"self-test failed: status {XSTATUS[status]}\n" in p.stderr


def fault_checks(c_dir: str | os.PathLike[str], spec: DesignSpec, codes: np.ndarray) -> dict[str, bool]:
    """Every check of the driver, provoked through the mock's fault knobs; ``True`` where it fires:

    * ``id``: an ID register of another device: init fails with XST_DEVICE_NOT_FOUND (exit 1);
    * ``config``: a CONFIG register of another shape: XST_INVALID_VERSION;
    * ``spec_hash``: a SPEC_HASH of another spec: XST_INVALID_VERSION;
    * ``code_range``: a code above CODE_MAX (one input at a time, and 2**32 - 1) is refused
      with XST_INVALID_PARAM before any bus write, while the valid vectors around it classify
      as the reference does;
    * ``stuck_busy``: a busy bit that never clears gives XST_TIMEOUT for every vector after the
      poll limit, and the program still ends;
    * ``d_zero``: forced D = 0 on core 0 gives y = 0 (``spec.y_dz``), dz bit 0, and the class of the others;
    * ``selftest``: ``<Design>_SelfTest`` passes on the healthy mock (exit 0) and, with the
      fault injected after the initialization, answers XST_DEVICE_NOT_FOUND for a wrong ID,
      XST_INVALID_VERSION for a wrong CONFIG or SPEC_HASH, and XST_FAILURE for a wrong known
      answer (forced D = 0 on core 0).
    """
    codes = np.asarray(codes, dtype=np.int64)[:16]
    exe = str(host_program(c_dir, f"{LOWER}_vectors"))
    text = "".join(" ".join(str(int(v)) for v in row) + "\n" for row in codes)
    out = {
        "id": _init_refused(exe, "--fault-id", text, "XST_DEVICE_NOT_FOUND"),
        "config": _init_refused(exe, "--fault-config", text, "XST_INVALID_VERSION"),
        "spec_hash": _init_refused(exe, "--fault-spec-hash", text, "XST_INVALID_VERSION"),
    }
    # valid vectors interleaved with ones that carry an out-of-range code in one input
    bad_rows = []
    for i in range(spec.n_inputs):
        for v in (spec.code_max + 1, 0xFFFFFFFF):
            row = codes[0].copy()
            row[i] = v
            bad_rows.append(row)
    mixed = np.array([r for k, bad in enumerate(bad_rows) for r in (codes[k % len(codes)], bad)], dtype=np.int64)
    valid = np.arange(len(mixed)) % 2 == 0
    rng = run_vectors(c_dir, spec, mixed, faults=["--unchecked-codes"])
    exp = reference.accelerator(spec, mixed[valid])
    out["code_range"] = bool(
        np.all(rng.status[~valid] == XSTATUS["XST_INVALID_PARAM"])
        and np.all(rng.polls[~valid] == 0)
        and np.all(rng.status[valid] == 0)
        and np.array_equal(rng.y[valid], exp.y)
        and np.array_equal(rng.cls[valid], driver_class(spec, exp.cls))
    )
    stuck = run_vectors(c_dir, spec, codes, faults=["--fault-stuck-busy"])
    out["stuck_busy"] = bool(
        np.all(stuck.status == XSTATUS["XST_TIMEOUT"])
        and np.all(stuck.polls == stuck.polls.max())
        and stuck.polls.max() > 0
    )
    dzr = run_vectors(c_dir, spec, codes, faults=["--fault-dz", "1"])
    exp = reference.accelerator(spec, codes)
    y = exp.y.copy()
    y[:, 0] = spec.y_dz[0] if spec.y_dz else 0  # no rule fired: the midpoint of the output range
    out["d_zero"] = bool(
        np.all(dzr.status == 0)
        and np.all(dzr.y == y)
        and np.all(dzr.dz & 1)
        and np.array_equal(dzr.cls, driver_class(spec, reference.argmax(y)))
    )
    healthy = _run([exe, "--selftest"], stdin="")
    out["selftest"] = bool(healthy.returncode == 0 and not healthy.stderr.strip()) and all(
        _selftest_fails(exe, flags, status)
        for flags, status in (
            (["--fault-id"], "XST_DEVICE_NOT_FOUND"),
            (["--fault-config"], "XST_INVALID_VERSION"),
            (["--fault-spec-hash"], "XST_INVALID_VERSION"),
            (["--fault-dz", "1"], "XST_FAILURE"),
        )
    )
    return out


# ---------------------------------------------------------------------------- the report section
def verify_c(
    spec: DesignSpec,
    model: TrainedModel,
    c_dir: str | os.PathLike[str],
    *,
    vectors: Any,
    trips: Trips | None = None,
    exhaustive_sweep: bool = True,
    build_board: bool = True,
    progress: ProgressFn | None = None,
) -> CReport:
    """Build the emitted C in *c_dir* and verify it (module doc): a :class:`CReport` (its
    ``to_dict`` is the JSON report's ``c`` section).

    Args:
        spec, model: the design spec and the model the C was emitted from.
        c_dir: the folder written by :func:`dsgen.emit.c.emit_c`.
        vectors: a :class:`dsgen.verify.vectors.VectorSet` (the GHDL vectors) or a count.
        trips: trips to replay (default: the embedded synthetic default data).
        exhaustive_sweep: run the sweep over all codes (when ``n * Wx <= 24``).
        build_board: also cross-build the bare-metal ELF (``make target``).

    Returns:
        ``{vectors, mismatches, first_mismatch, exhaustive, trip_segments, trip_mismatches,
        trip_identical, faults, host_build, target_build, ok}``; ``exhaustive`` is the dict of
        :func:`exhaustive` or ``None`` (with ``exhaustive_skipped`` saying why).

    Raises:
        ToolError: gcc, make or arm-none-eabi-gcc missing, or a build failed.
        VerificationError: *c_dir* was emitted from another spec or model, or a program failed.
    """
    from dsgen.verify import gcc
    from dsgen.verify.vectors import make_vectors

    say = progress or silent
    info = check_emitted_from(c_dir, spec, model)
    with_app = bool(info.get("with_app"))  # an accelerator-only folder: no application to replay or link
    findings, table_entries = integrity_findings(c_dir, spec, model, info)
    modified = check_manifest(c_dir)
    say(
        f"integrity: every emitted file against the spec's rendering, {table_entries} C table entries against the "
        "spec: " + (f"{len(findings)} differences, first {findings[0].describe()}" if findings else "identical")
    )
    host = gcc.build_host(c_dir, progress=say)
    report: dict[str, Any] = {
        "host_build": {"seconds": round(host.seconds, 3), "warnings": host.warnings},
        "integrity": [f.to_dict() for f in findings],
        "table_entries_checked": table_entries,
        "modified_files": modified,
    }
    if build_board:
        tgt = gcc.build_target(c_dir, with_app=with_app, progress=say)
        report["target_build"] = {
            "seconds": round(tgt.seconds, 3),
            "warnings": tgt.warnings,
            ("elf" if with_app else "library"): str(Path(c_dir) / (TARGET_ELF if with_app else TARGET_LIB)),
            "bare_metal": True,
        }
    else:
        report["target_build"] = None
    vs = make_vectors(spec, int(vectors)) if isinstance(vectors, (int, np.integer)) else vectors
    say(f"vectors: {len(vs)} through the C driver path")
    vres = check_vectors(spec, vs.codes, run_vectors(c_dir, spec, vs.codes), vs.expected)
    report.update(
        vectors=vres["vectors"],
        mismatches=vres["mismatches"],
        first_mismatch=vres["first_mismatch"],
        max_polls=vres["max_polls"],
    )
    if exhaustive_sweep and sweep_fits(spec):
        report["exhaustive"] = exhaustive(c_dir, spec, progress=say)
    else:
        report["exhaustive"] = None
        report["exhaustive_skipped"] = (
            "disabled"
            if not exhaustive_sweep
            else f"2**{spec.n_inputs * spec.input_bits} codes exceed 2**{MAX_SWEEP_BITS}"
        )
    if with_app:
        canonical = trips is None
        if trips is None:
            from dsgen.pipeline import default_trips

            trips = default_trips().trips  # parsed from its canonical CSV
        rep = trip_replay(c_dir, spec, model, trips, canonical=canonical, progress=say)
        report.update(
            trip_segments=rep["trip_segments"],
            trip_mismatches=rep["trip_mismatches"],
            trip_identical=rep["identical"],
            trip_first_mismatch=rep["first_mismatch"],
            trip_pipeline=rep["pipeline"],
        )
    else:
        report.update(trip_segments=0, trip_mismatches=0, trip_identical=None, trip_first_mismatch=None)
    report["faults"] = fault_checks(c_dir, spec, vs.codes)
    ex = report["exhaustive"]
    report["checks"] = {
        "manifest": "FAIL" if modified else "pass",
        "files_vs_spec": "FAIL" if any(f.check == "files" for f in findings) else "pass",
        "c_tables": "FAIL" if any(f.check == "c_tables" for f in findings) else "pass",
        "driver_vectors": "FAIL" if report["mismatches"] else "pass",
        "exhaustive": ("FAIL" if ex["mismatches"] else "pass")
        if ex is not None
        else f"not run ({report['exhaustive_skipped']})",
        "trip_replay": ("FAIL" if report["trip_mismatches"] else "pass")
        if with_app
        else "not run (accelerator-only folder: no application)",
        "driver_checks": "FAIL" if not all(report["faults"].values()) else "pass",
        "board_build": ("pass" if with_app else "pass (the driver library)") if build_board else "not run (disabled)",
    }
    report["ok"] = all(not v.startswith("FAIL") for v in report["checks"].values())
    return CReport(report)


def integrity_findings(
    c_dir: str | os.PathLike[str], spec: DesignSpec, model: TrainedModel | None, info: dict[str, Any]
) -> tuple[list[Finding], int]:
    """Every file of *c_dir* against what the spec, model and recorded options render, and
    the C model's tables against the spec's: (findings, table entries compared)."""
    files = emitted_files(spec, model if info.get("with_app") else None, options_from_info(info))
    findings = compare_with_render(c_dir, files)
    tables, entries = check_c_tables(spec, c_dir)
    return findings + tables, entries


def summary(report: dict[str, Any]) -> str:
    """A few lines of text for the ``c`` section of a verify report."""
    integ = report.get("integrity", [])
    lines = [
        f"C integrity: every file against the spec, {report.get('table_entries_checked', 0)} C table entries: "
        + (f"{len(integ)} differences" if integ else "identical")
    ]
    lines += [f"C differs: {f['path']}: {f['message']}" for f in integ[:5]]
    if report.get("modified_files"):
        lines.append(f"C modified since emission (manifest): {', '.join(report['modified_files'])}")
    ex = report.get("exhaustive")
    ex_txt = (
        f"exhaustive {ex['codes']} code vectors: {ex['mismatches']} mismatches (digest {ex['digest']})"
        if ex
        else f"exhaustive sweep skipped ({report.get('exhaustive_skipped')})"
    )
    tb = report.get("target_build")
    faults = ", ".join(f"{k} {'ok' if v else 'FAILED'}" for k, v in report.get("faults", {}).items())
    return "\n".join(
        lines
        + [
            f"C: host build clean ({report['host_build']['warnings']} warnings); "
            + ("board driver library" if tb and "library" in tb else "board ELF")
            + (f" built, bare metal ({tb['warnings']} warnings)" if tb else " not built"),
            f"C driver path: {report['vectors']} vectors, {report['mismatches']} mismatches (max {report['max_polls']} polls)",
            f"C model: {ex_txt}",
            (
                f"C application: trip replay {report['trip_segments']} segments, {report['trip_mismatches']} mismatches"
                + (" (log byte-identical)" if report.get("trip_identical") else "")
            )
            if report.get("trip_identical") is not None
            else "C application: none (accelerator-only folder: the model's inputs are not the driving-style features)",
            f"C driver checks: {faults}",
            "C checks: " + ", ".join(f"{k} {v}" for k, v in report.get("checks", {}).items()),
        ]
    )
