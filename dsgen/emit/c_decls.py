"""The declarations of the generated C, prepared in Python: the one place that turns the design
spec and the model file into C literals, tables and names (the templates only loop over them).

From the :class:`~dsgen.quantized.design.DesignSpec`: every hardware number (formats, shifts, ROM
and consequent tables, divider constants, latency, normalization ranges, quantization) and the
register map, which renders ``<design>_hw.h`` itself (:meth:`RegisterMap.render_c_header`).
From the :class:`~dsgen.model_file.TrainedModel`: what the spec does not (yet) carry, the
steady car-following premises and split rule and the personalization planes with their minimum
safe THW. :func:`c_declarations` checks that model and spec belong together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from dsgen.data.schema import CANONICAL_COLUMNS
from dsgen.emit.ir import register_binding
from dsgen.errors import DsgenError, SpecError
from dsgen.features import FEATURE_NAMES, Premises
from dsgen.model_file import TrainedModel, require_driving_style
from dsgen.personalize import DEFAULT_LEARNING_SEGMENTS, LEARNING_SEGMENTS_RANGE, LogColumn, log_columns, premises_of
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.regmap import ADDRESS_BLOCK_BYTES, DEFAULT_BASE_ADDRESS, check_base_address
from dsgen.reference import divider_cases

#: Macro prefix of the register map and the C names (``DSGEN_ID_OFFSET``, ``dsgen_app_t``).
PREFIX: str = "DSGEN"
#: Driver type prefix, embeddedsw style (``Dsgen_CfgInitialize``).
DESIGN: str = "Dsgen"
#: File and function prefix (``dsgen_hw.h``, ``dsgen_app_run``).
LOWER: str = "dsgen"
#: The Xilinx BSP status codes the driver returns (values of xstatus.h).
XSTATUS: dict[str, int] = {
    "XST_SUCCESS": 0,
    "XST_FAILURE": 1,
    "XST_DEVICE_NOT_FOUND": 2,
    "XST_INVALID_VERSION": 4,
    "XST_NO_DATA": 13,
    "XST_INVALID_PARAM": 15,
    "XST_DEVICE_BUSY": 21,
    "XST_TIMEOUT": 31,
}
#: Default status reads before the driver times out, per cycle of accelerator latency.
POLL_LIMIT_PER_LATENCY_CYCLE: int = 16
#: Widest integer the C model computes with (u64 / s64).
C_WORD_BITS: int = 64
#: Accepted ``poll_limit`` (a u32 count of STATUS reads) and ``mock_cycles_per_access``.
POLL_LIMIT_RANGE: tuple[int, int] = (1, 0xFFFFFFFF)
MOCK_CYCLES_RANGE: tuple[int, int] = (1, 1_000_000)


@dataclass(frozen=True)
class Digest:
    """The per-code digest of the exhaustive sweep (splitmix64 finalizer constants)."""

    seed: int = 0x9E3779B97F4A7C15
    s1: int = 30
    m1: int = 0xBF58476D1CE4E5B9
    s2: int = 27
    m2: int = 0x94D049BB133111EB
    s3: int = 31

    def c(self) -> dict[str, str]:
        """The constants as C literals."""
        return {
            "seed": f"0x{self.seed:016X}ULL",
            "m1": f"0x{self.m1:016X}ULL",
            "m2": f"0x{self.m2:016X}ULL",
            "s1": str(self.s1),
            "s2": str(self.s2),
            "s3": str(self.s3),
        }


DIGEST = Digest()
#: Codes per digest block of the sweep (2**16).
SWEEP_BLOCK_BITS: int = 16


@dataclass(frozen=True)
class BoardOptions:
    """Addresses of the board build (``xparameters.h`` stand-in and the linker script).

    Attributes:
        base_address: AXI4-Lite base of the accelerator (the first M_AXI_GP0 slave in Vivado).
        vbus_address: base of the vehicle-bus gateway mailbox of ``target/hal_mailbox.c``.
        ddr_origin, ddr_length: the DDR region the image is linked to.
        stack_bytes: stack size of the bare-metal image.
    """

    base_address: int = DEFAULT_BASE_ADDRESS
    vbus_address: int = 0x43C10000
    ddr_origin: int = 0x00100000
    ddr_length: int = 0x3FF00000
    stack_bytes: int = 0x10000

    def __post_init__(self) -> None:
        """Both AXI slaves start an address block of their own, outside the DDR image (:class:`SpecError`)."""
        for name in ("base_address", "vbus_address"):
            check_base_address(getattr(self, name), name)
        if self.base_address == self.vbus_address:
            raise SpecError(
                f"base_address 0x{self.base_address:08X} is the vehicle-bus mailbox's address block (vbus_address)"
            )
        ddr_end = self.ddr_origin + self.ddr_length
        for name in ("base_address", "vbus_address"):
            start = getattr(self, name)
            if start < ddr_end and self.ddr_origin < start + ADDRESS_BLOCK_BYTES:
                raise SpecError(
                    f"{name} 0x{start:08X} lies in the DDR region the image is linked to "
                    f"(0x{self.ddr_origin:08X}..0x{ddr_end - 1:08X})"
                )


@dataclass(frozen=True)
class CAppOptions:
    """Options of the generated application (``dsgen emit-c``).

    Attributes:
        learning_segments: valid classifications of a drive before the first THW is sent.
        poll_limit: status reads before the driver's timeout; ``None``:
            :data:`POLL_LIMIT_PER_LATENCY_CYCLE` times the spec's latency in cycles.
        mock_cycles_per_access: accelerator clock cycles that one AXI access takes in the
            host mock (a PS general-purpose port access costs several PL cycles).
        board: addresses of the board build.
    """

    learning_segments: int = DEFAULT_LEARNING_SEGMENTS
    poll_limit: int | None = None
    mock_cycles_per_access: int = 8
    board: BoardOptions = field(default_factory=BoardOptions)

    def __post_init__(self) -> None:
        for name, (lo, hi) in (
            ("learning_segments", LEARNING_SEGMENTS_RANGE),
            ("mock_cycles_per_access", MOCK_CYCLES_RANGE),
            ("poll_limit", POLL_LIMIT_RANGE),
        ):
            v = getattr(self, name)
            if name == "poll_limit" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise DsgenError(f"option {name}={v!r}: expected an integer in {lo}..{hi}")


def c_double(value: float, what: str = "value") -> str:
    """A C double literal that reads back as exactly *value* (shortest round-trip repr)."""
    v = float(value)
    if not math.isfinite(v):
        raise DsgenError(f"{what} = {v!r} cannot be a C constant (expected a finite number)")
    text = repr(v)
    return text if ("." in text or "e" in text) else text + ".0"


def c_int64(v: int) -> str:
    """A C integer literal of type long long (INT64_MIN spelled without overflow)."""
    v = int(v)
    if v == -(1 << 63):
        return "(-9223372036854775807LL - 1LL)"
    return f"{v}LL"


def check_spec_for_c(spec: DesignSpec) -> None:
    """Refuse a spec whose integers the C model cannot hold in 64-bit words (:class:`SpecError`)."""
    mu = spec.mu_fmt.width
    if mu > 32:
        raise SpecError(f"the C model stores MF words as u32; mu_fmt {spec.mu_fmt} has {mu} bits")
    prev = mu
    for k, f in enumerate(spec.prod_fmts):
        if prev + mu > C_WORD_BITS:
            raise SpecError(f"product stage p{k + 2}: {prev} x {mu} bits exceed the C model's {C_WORD_BITS}-bit words")
        prev = f.width
    if spec.w_fmt.width + spec.c_fmt.width > C_WORD_BITS - 1 or spec.n_fmt.width > C_WORD_BITS:
        raise SpecError(f"N = sum w*c needs {spec.n_fmt.width} bits; the C model computes it in s64")
    if spec.d_fmt.width > C_WORD_BITS - 1:
        raise SpecError(f"D needs {spec.d_fmt.width} bits; the C divider's partial remainder needs D < 2**63")
    if spec.y_fmt.width > 32:
        raise SpecError(f"y_fmt {spec.y_fmt} is wider than the 32-bit OUTPUT registers")
    if divider_cases(spec).quotient_saturates:
        raise SpecError(
            f"a {spec.div_quotient_bits}-bit quotient can exceed y_fmt {spec.y_fmt}; the C model's "
            "divider saturates only on overflow (build the spec with div_quotient_bits < y width)"
        )


def _divider_decls(spec: DesignSpec) -> dict[str, Any]:
    """The divider's case split, :func:`dsgen.reference.divider_cases`, as C constants: the
    overflow test (one of ``div_ovf_shift``, ``div_ovf_round`` with ``div_ovf_rshift``,
    ``div_ovf_all``), the saturation values ``y_max`` / ``y_min`` and the dividend shift."""
    cases = divider_cases(spec)
    d_shift = cases.ovf_d_shift
    return {
        "div_shift": cases.dividend_shift,
        "div_quotient_bits": spec.div_quotient_bits,
        "div_ovf_shift": cases.ovf_a_shift,
        "div_ovf_all": cases.ovf_any,
        "div_ovf_round": f"{cases.ovf_d_round}ULL" if d_shift is not None else None,
        "div_ovf_rshift": d_shift,
        "y_max": str(cases.y_max),
        "y_min": f"({cases.y_min + 1} - 1)",
    }


#: Pseudo-random code vectors tried for the self-test's known answer after the mid and MF-peak codes.
SELFTEST_RANDOM_CANDIDATES: int = 64


def c_s32(v: int) -> str:
    """A C literal of the s32 value *v* (INT32_MIN spelled without overflow)."""
    v = int(v)
    if not -(1 << 31) <= v < 1 << 31:
        raise SpecError(f"{v} does not fit an s32")
    return "(-2147483647 - 1)" if v == -(1 << 31) else str(v)


def selftest_decls(spec: DesignSpec) -> dict[str, Any]:
    """The known-answer inference of ``<Design>_SelfTest``, computed by the bit-accurate
    reference (:func:`dsgen.reference.accelerator`).

    Candidates, in order: every input at its mid code, the grid of MF peak codes of each core
    (as the ``mf_centre`` test vectors), then :data:`SELFTEST_RANDOM_CANDIDATES` seeded random
    vectors. The first one of the best score is taken; the score prefers, in turn, core 0 with
    D != 0 and y != 0 (so that a forced D = 0 on core 0 changes the answer), no core with D = 0,
    and the most cores with y != 0.

    Returns ``{codes, outputs, cls, dz_mask, kind, y_real}``: C literals of the codes (u32),
    of the expected OUTPUT_k words (s32), CLASS and the STATUS dz field, the vector's origin,
    and the outputs' real values (for the comment).
    """
    import itertools

    import numpy as np

    from dsgen import reference

    n, K, Q = spec.n_inputs, spec.n_cores, spec.code_max + 1
    cands: list[tuple[str, list[int]]] = [("every input at its mid code", [Q // 2] * n)]
    mf = spec.mf_rom_array()  # (K, n, m, Q)
    for k in range(K):
        peaks = [np.argmax(mf[k, i], axis=1) for i in range(n)]
        for combo in itertools.islice(itertools.product(*peaks), 256):
            cands.append((f"MF peak codes of core {k}", [int(c) for c in combo]))
    rng = np.random.default_rng(0)
    for row in rng.integers(0, Q, size=(SELFTEST_RANDOM_CANDIDATES, n)):
        cands.append(("seeded random codes", [int(c) for c in row]))
    codes = np.array([c for _, c in cands], dtype=np.int64)
    tr = reference.accelerator(spec, codes)
    score = [
        (bool(tr.y[j, 0] != 0 and not tr.dz[j, 0]), bool(not tr.dz[j].any()), int(np.count_nonzero(tr.y[j])))
        for j in range(len(cands))
    ]
    best = max(range(len(cands)), key=lambda j: (score[j], -j))
    dz = int(sum(int(bool(tr.dz[best, k])) << k for k in range(K)))
    return {
        "codes": [f"{c}U" for c in cands[best][1]],
        "outputs": [c_s32(v) for v in tr.y[best]],
        "cls": f"{int(tr.cls[best]) if spec.regmap.has('CLASS') else 1}U",  # no CLASS: the driver's 1
        "dz_mask": f"0x{dz:X}U",
        "kind": cands[best][0],
        "y_real": [f"{float(v) * 2.0**-spec.y_fmt.frac_bits:.6g}" for v in tr.y[best]],
    }


def _rows(values: list[int], per_row: int, fmt=str) -> list[str]:
    return [", ".join(fmt(v) for v in values[i : i + per_row]) for i in range(0, len(values), per_row)]


def _log_c(columns: tuple[LogColumn, ...]) -> list[dict[str, str]]:
    """printf format and C expression of every log column (the C side of :func:`log_columns`)."""
    exprs = {
        "trip_id": ("%s", "id"),
        "segment": ("%lu", "(unsigned long)c->segment"),
        "start_s": ("%.17g", "c->start_s"),
        "n_samples": ("%lu", "(unsigned long)c->n_samples"),
        "raw": ("%.17g", "c->raw[{i}]"),
        "norm": ("%.17g", "c->norm[{i}]"),
        "code": ("%lu", "(unsigned long)c->code[{i}]"),
        "y": ("%ld", "(long)c->y[{i}]"),
        "dz": ("%lu", "(unsigned long)c->dz_mask"),
        "class": ("%lu", "(unsigned long)c->cls"),
        "status": ("%d", "c->status"),
        "n_learned": ("%lu", "(unsigned long)c->n_learned"),
        "thw_rms_mean_s": ("%.17g", "c->thw_rms_mean_s"),
        "tith_n_mean": ("%.17g", "c->tith_norm_mean"),
        "thw_s": ("%.17g", "c->thw_s"),
        "sent": ("%lu", "(unsigned long)c->sent"),
    }
    out = []
    for n, col in enumerate(columns):
        fmt, expr = exprs[col.kind]
        out.append({"fmt": fmt, "expr": expr.format(i=col.index), "sep": "\\n" if n == len(columns) - 1 else ","})
    return out


def _premise_decls(p: Premises) -> list[dict[str, str]]:
    if p.min_stretch_samples > 2 * p.piece_samples:
        raise DsgenError(
            f"premise min_stretch_s = {p.min_stretch_s} is longer than two pieces: the streaming "
            f"split emits a piece once {2 * p.piece_samples} samples are seen"
        )
    return [
        {"name": "MAX_RANGE_M", "value": c_double(p.max_range_m), "doc": "range_m <= this (m)"},
        {"name": "MIN_SPEED_MPS", "value": c_double(p.min_speed_mps), "doc": "speed_mps >= this (m/s)"},
        {"name": "MAX_ABS_TTCI", "value": c_double(p.max_abs_ttci), "doc": "|range_rate / range| <= this (1/s)"},
        {"name": "MAX_GAP_S", "value": c_double(p.max_gap_s), "doc": "a larger time step ends a stretch (s)"},
        {"name": "MIN_STRETCH_SAMPLES", "value": f"{p.min_stretch_samples}U", "doc": "shortest kept stretch"},
        {"name": "PIECE_SAMPLES", "value": f"{p.piece_samples}U", "doc": "samples per piece P (the last: P..2P-1)"},
        {
            "name": "MAX_THW_RMS_S",
            "value": c_double(p.max_thw_rms_s),
            "doc": "pieces with a larger THW_RMS are dropped (s)",
        },
        {"name": "THW_STAR_S", "value": c_double(p.thw_star_s), "doc": "THW* of TETH and TITH (s)"},
        {"name": "SAMPLE_PERIOD_S", "value": c_double(p.sample_period_s), "doc": "tau_s (s)"},
    ]


def check_model_matches_spec(spec: DesignSpec, model: TrainedModel) -> None:
    """Raise :class:`DsgenError` when *model* is not the model *spec* was built from."""
    if (spec.n_inputs, spec.n_cores) != (model.n_inputs, model.n_clusters):
        raise DsgenError(
            f"the spec has {spec.n_inputs} inputs x {spec.n_cores} cores, the model "
            f"{model.n_inputs} x {model.n_clusters}"
        )
    if spec.model_sha256 and model.file_sha256 and spec.model_sha256 != model.file_sha256:
        raise DsgenError(
            f"the spec was built from model {spec.model_sha256[:12]}..., not from this model "
            f"({model.file_sha256[:12]}...)"
        )
    if tuple(spec.norm_lo) != tuple(float(v) for v in model.norm_lo) or tuple(spec.norm_hi) != tuple(
        float(v) for v in model.norm_hi
    ):
        raise DsgenError("the spec's normalization ranges differ from the model's")


def _offsets_of(spec: DesignSpec, source: str, count: int) -> list[str]:
    """The ``_hw.h`` offset macros of the registers whose field reads *source* (``feature``:
    input i's code, ``output``: core k's y), by index: the register bindings of the same IR the
    VHDL decoder implements (:func:`dsgen.emit.ir.register_binding`)."""
    found: dict[int, str] = {}
    for r in spec.regmap:
        for f in register_binding(spec, r).reads:
            if f.source == source and f.index is not None:
                found[f.index] = f"{PREFIX}_{r.name}_OFFSET"
    if sorted(found) != list(range(count)):
        raise SpecError(f"the register map binds {source} registers {sorted(found)}, expected 0..{count - 1}")
    return [found[i] for i in range(count)]


def c_declarations(
    spec: DesignSpec, model: TrainedModel | None, options: CAppOptions = CAppOptions()
) -> dict[str, Any]:
    """Everything the C templates render: names, literals, tables.

    With *model* ``None`` only the accelerator's declarations (driver, bit-exact model, mock):
    for a spec whose inputs are not the application's three features.

    Raises:
        SpecError: a spec the 64-bit C model cannot hold.
        DsgenError: a model that does not belong to the spec, or premises the streaming
            detector cannot implement.
        ModelFileError: not a driving-style model (:func:`~dsgen.model_file.require_driving_style`).
    """
    if model is not None:
        require_driving_style(model, "emit-c")
    check_spec_for_c(spec)
    rm = spec.regmap
    n, K = spec.n_inputs, spec.n_cores
    mf = spec.mf_rom_array()
    board = options.board
    total_bits = n * spec.input_bits
    decls: dict[str, Any] = {
        "prefix": PREFIX,
        "design": DESIGN,
        "lower": LOWER,
        "with_app": model is not None,
        "n_inputs": n,
        "n_mfs": spec.n_mfs,
        "n_rules": spec.n_rules,
        "n_cores": K,
        "n_codes": 1 << spec.input_bits,
        "input_bits": spec.input_bits,
        "code_max": spec.code_max,
        "mu_fmt": str(spec.mu_fmt),
        "c_fmt": str(spec.c_fmt),
        "n_fmt": str(spec.n_fmt),
        "d_fmt": str(spec.d_fmt),
        "y_fmt": str(spec.y_fmt),
        **_divider_decls(spec),
        "mf_rom": [
            [[", ".join(f"{int(v)}U" for v in mf[k, i, :, q]) for q in range(1 << spec.input_bits)] for i in range(n)]
            for k in range(K)
        ],
        "levels": [
            {
                "input": i,
                "prev": "mu0" if i == 1 else f"p{i - 1}",
                "width_in": spec.n_mfs**i,
                "width_out": spec.n_mfs ** (i + 1),
                "shift": spec.prod_shifts[i - 1],
            }
            for i in range(1, n)
        ],
        "w_name": "mu0" if n == 1 else f"p{n - 1}",
        "rule_tables": []
        if spec.is_grid and spec.and_method == "prod" and not spec.is_linear and not spec.rule_connectives
        else [", ".join(f"{t}U" for t in row) for row in spec.rule_mf],
        "and_min": spec.and_method == "min",
        # OR rules (docs/rules.md): per rule 0 AND, 1 max OR, V_r probor OR (w = V_r - p_n)
        "rule_or": _rows(list(spec.rule_or_words), 16, lambda v: f"{v}U") if spec.rule_connectives else [],
        "or_max": spec.or_method == "max",
        "prod_shifts": ", ".join(f"{s}U" for s in (0, *spec.prod_shifts)),
        "y_dz": ", ".join(str(v) for v in spec.y_dz),
        "d_one": f"{spec.d_one}" if spec.defuzz == "wtsum" else "",
        "c_rom": [_rows([int(v) for v in spec.c_rom[k]], 6, c_int64) for k in range(K)],
        "f_fmt": "" if spec.f_fmt is None else str(spec.f_fmt),
        "lin_rom": [[", ".join(c_int64(int(v)) for v in row) for row in core] for core in spec.lin_rom],
        "feature_offsets": _offsets_of(spec, "feature", n),
        "output_offsets": _offsets_of(spec, "output", K),
        "has_class_register": rm.has("CLASS"),
        "poll_limit": options.poll_limit or POLL_LIMIT_PER_LATENCY_CYCLE * spec.latency_cycles,
        "mock_cycles_per_access": options.mock_cycles_per_access,
        "xstatus": XSTATUS,
        "digest": DIGEST.c(),
        "total_bits": total_bits,
        "default_block_bits": min(SWEEP_BLOCK_BITS, total_bits),
        "board": {
            "base_address": f"0x{board.base_address:08X}U",
            "high_address": f"0x{board.base_address + rm.span_bytes - 1:08X}U",
            "vbus_address": f"0x{board.vbus_address:08X}U",
            "ddr_origin": f"0x{board.ddr_origin:08X}",
            "ddr_length": f"0x{board.ddr_length:08X}",
            "stack_bytes": f"0x{board.stack_bytes:X}",
        },
    }
    decls["selftest"] = selftest_decls(spec)
    if model is None:
        return decls
    check_model_matches_spec(spec, model)
    premises = premises_of(model)  # its thw_star_s is the model's (checked at load)
    planes = []
    for k, pl in enumerate(model.planes):
        p0, p1, p2 = (c_double(v, f"planes[{k}].coefficients") for v in pl["coefficients"])
        planes.append(
            {"p0": p0, "p_thw": p1, "p_tith": p2, "min_thw_s": c_double(pl["min_thw_s"], f"planes[{k}].min_thw_s")}
        )
    columns = log_columns(n, K)
    docs = {"thw_rms": "THW_RMS (s)", "teth": "TETH (s)", "tith": "TITH (s^2)"}
    decls.update(
        {
            "code_max_literal": c_double(float(spec.code_max)),
            "half_literal": c_double(0.5),
            "learning_segments": options.learning_segments,
            "features": [{"name": f, "index": i, "doc": docs.get(f, f)} for i, f in enumerate(FEATURE_NAMES)],
            "premises": _premise_decls(premises),
            "norm_lo": [c_double(v, "norm_lo") for v in spec.norm_lo],
            "norm_hi": [c_double(v, "norm_hi") for v in spec.norm_hi],
            "planes": planes,
            "sample_rate_hz": f"{1.0 / premises.sample_period_s:g}",
            "trip_columns": list(CANONICAL_COLUMNS),
            "log_header": ",".join(c.name for c in columns),
            "log_c": _log_c(columns),
        }
    )
    return decls
