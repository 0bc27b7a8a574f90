"""The bit-accurate integer reference of the accelerator, one function per hardware stage.

Every function is named after the VHDL entity it models, reads its widths, shifts and tables
from the :class:`~dsgen.quantized.design.DesignSpec` only, and works on integer numpy arrays
vectorized over many inputs (leading axis ``N``). The VHDL testbench and the C code are
checked bit for bit against these functions. The arithmetic is ``docs/datapath.md``.

Stages (arch ``paper``)::

    quantize_inputs  x in [0,1]            -> codes      (N, n)       PS side (C)
    mf_rom           codes                 -> mu         (N, n, m)
    rule_product     mu                    -> w          (N, R)       (stages p_2..p_n)
    consequents      codes                 -> f          (N, R)       first order only
    sum_of_products  w, c or f / w, 1      -> N, D       (N,)
    divider          N, D                  -> y, dz      (N,)
    argmax           y of all cores        -> class      (N,) in 1..K

Cores are numbered ``core = 0..K-1`` (cluster ``core + 1``), like the OUTPUT_k registers.
All values stay within int64: the spec guarantees ``N`` fits 63 bits and the divider is a
restoring divider whose partial remainder never exceeds ``2 D``. :func:`divider_cases` is the
divider's case split (D = 0, overflow, saturation) in constants, shared with the C model.

:class:`GridEvaluator` computes the same integers on blocks of the code grid (every code
vector with fixed leading codes), the one grid evaluation of the integer datapath: the
fidelity sweep (:mod:`dsgen.fidelity`) and the C model's exhaustive check
(:mod:`dsgen.verify.c_run`) use it, up to :data:`MAX_SWEEP_BITS` input bits.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np

from dsgen.errors import DataError, SpecError
from dsgen.quantized.design import DesignSpec, or_complement, stage_op
from dsgen.quantized.fixed import FixFormat, FixRound, FixSaturate

__all__ = [
    "CoreTrace",
    "AcceleratorTrace",
    "ArchStages",
    "arch_stages",
    "normalize",
    "quantize_inputs",
    "mf_rom",
    "rule_product_stages",
    "rule_product",
    "consequents",
    "sum_of_products",
    "DividerCases",
    "divider_cases",
    "divider",
    "divider_fast",
    "divisor",
    "dz_output",
    "argmax",
    "argmax_cores",
    "anfis_core",
    "accelerator",
    "classify",
    "y_to_float",
    "MAX_SWEEP_BITS",
    "sweep_fits",
    "check_sweep_fits",
    "grid_layout",
    "GridBlock",
    "GridEvaluator",
    "evaluate_grid",
]


def _check(fmt: FixFormat, values: np.ndarray, what: str) -> None:
    if not fmt.fits(values):
        raise OverflowError(
            f"{what} leaves its format {fmt}: [{values.min()}, {values.max()}] "
            f"not within [{fmt.min_int}, {fmt.max_int}] (a range-analysis bug)"
        )


# ---- stage 0: PS side ------------------------------------------------------------------------
def normalize(spec: DesignSpec, x_raw: np.ndarray) -> np.ndarray:
    """Min-max normalization ``(x - norm_lo) / (norm_hi - norm_lo)`` in float64, not clipped."""
    x = np.asarray(x_raw, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != spec.n_inputs:
        raise DataError(f"features must have shape (N, {spec.n_inputs}), got {x.shape}")
    lo = np.asarray(spec.norm_lo)
    return (x - lo) / (np.asarray(spec.norm_hi) - lo)


def quantize_inputs(spec: DesignSpec, x_norm: np.ndarray) -> np.ndarray:
    """Codes ``clamp(floor(x * (2**Wx - 1) + 0.5), 0, 2**Wx - 1)`` (int64, shape ``(N, n)``).

    The float64 operations are exactly these, in this order, so the C side
    (``floor(x * 255.0 + 0.5)`` in double) gives the same codes.
    """
    x = np.asarray(x_norm, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != spec.n_inputs:
        raise DataError(f"normalized features must have shape (N, {spec.n_inputs}), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise DataError("normalized features contain NaN or infinity")
    q = FixRound(spec.input_rounding).to_int(x * float(spec.code_max))
    return FixSaturate(spec.input_saturation).apply(q, spec.in_fmt)


# ---- stage 1-5: the core ----------------------------------------------------------------------
def mf_rom(spec: DesignSpec, core: int, codes: np.ndarray) -> np.ndarray:
    """Membership words ``mu[:, i, j] = mf_rom[core][i][j][codes[:, i]]``, shape ``(N, n, m)``."""
    codes = np.asarray(codes)
    if codes.ndim != 2 or codes.shape[1] != spec.n_inputs:
        raise DataError(f"codes must have shape (N, {spec.n_inputs}), got {codes.shape}")
    if codes.size and (codes.min() < 0 or codes.max() > spec.code_max):
        raise DataError(f"codes must lie in 0..{spec.code_max}")
    t = spec.mf_rom_array()[core]  # (n, m, Q)
    return np.stack([t[i][:, codes[:, i]].T for i in range(spec.n_inputs)], axis=1)


def rule_product_stages(spec: DesignSpec, mu: np.ndarray) -> tuple[np.ndarray, ...]:
    """The product stages ``p_2..p_n`` (each ``(N, R)``): ``p_k = (p_{k-1} * mu_k) >> shift_k``
    (min AND: ``p_k = min(p_{k-1}, mu_k)``)."""
    idx = np.asarray(spec.rule_mf)
    rounding = FixRound(spec.prod_rounding)
    p = mu[:, 0, idx[:, 0]]
    out = []
    if spec.rule_connectives:  # OR rules: each rule its own op, every stage mu_fmt (stage_op)
        ops = np.asarray(spec.rule_ops)
        groups = [(op, ops == op) for op in sorted(set(spec.rule_ops))]
        for k in range(1, spec.n_inputs):
            t = mu[:, k, idx[:, k]]
            nxt = np.empty_like(p)
            for op, sel in groups:
                nxt[:, sel] = stage_op(op, p[:, sel], t[:, sel], spec.prod_shifts[k - 1])
            p = nxt
            out.append(p)
        return tuple(out)
    for k in range(1, spec.n_inputs):
        if spec.and_method == "min":
            p = np.minimum(p, mu[:, k, idx[:, k]])
        else:
            p = rounding.shift_right(p * mu[:, k, idx[:, k]], spec.prod_shifts[k - 1])
        out.append(p)
    return tuple(out)


def rule_product(spec: DesignSpec, mu: np.ndarray) -> np.ndarray:
    """Rule weights ``w`` ``(N, R)``: the last product stage (``mu_{1,j_1}`` for n = 1)."""
    stages = rule_product_stages(spec, mu)
    return or_complement(spec, stages[-1] if stages else mu[:, 0, np.asarray(spec.rule_mf)[:, 0]])


def consequents(spec: DesignSpec, core: int, codes: np.ndarray) -> np.ndarray:
    """The ``v`` operand of the N sum: ``c_rom[core]`` ``(R,)`` for zero order; first order the
    exact ``f_r = c_rom[core][r] + sum_i lin_rom[core][r][i] * codes[:, i]``, int64 ``(N, R)``
    (``f_fmt``, registered when the MF ROMs read the codes)."""
    c = spec.c_rom_array()[core]
    if not spec.is_linear:
        return c
    codes = np.asarray(codes, dtype=np.int64)
    return c[None, :] + codes @ spec.lin_rom_array()[core].T


def sum_of_products(spec: DesignSpec, u: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
    """Exact ``sum_r u_r v_r`` per row (``v=None``: ``v_r = 1``, the D module), int64 ``(N,)``.

    With ``u = w`` and ``v = c_rom[core]`` (or the first-order ``f`` ``(N, R)``, one row per
    input) this is ``N``; with ``v = None`` it is ``D``. The sums are exact, so the module's
    halving order does not change the result.
    """
    u = np.asarray(u, dtype=np.int64)
    if u.ndim != 2 or u.shape[1] != spec.n_rules:
        raise DataError(f"u must have shape (N, {spec.n_rules}), got {u.shape}")
    if v is None:
        return u.sum(axis=1)
    v = np.asarray(v, dtype=np.int64)
    if v.ndim == 2:
        return (u * v).sum(axis=1)
    return u @ v


#: Widest right shift of a non-negative int64 (or u64) magnitude that is defined: ``a >> 63`` is 0
#: for every ``a < 2**63``, so a wider shift is clamped to it.
_MAX_RSHIFT: int = 63
#: ``ceil(D / 2**k)`` as ``(D + 2**k - 1) >> k`` stays within 63 bits for ``k`` below this.
_MAX_CEIL_SHIFT: int = 62


@dataclass(frozen=True)
class DividerCases:
    """The divider's case split (``docs/datapath.md``, stage 4) in integer constants: the one
    definition that :func:`divider`, :func:`divider_fast` and the C model's divider
    (:func:`dsgen.emit.c_decls.c_declarations`) follow. ``a = |N|``, ``s = div_shift``,
    ``Q = div_quotient_bits``.

    * ``D == 0``: ``y = 0``, ``dz``.
    * Overflow (the quotient needs more than Q bits, ``(a * 2**s) >> Q >= D``), tested by
      exactly one of: ``(a >> ovf_a_shift) >= D`` when ``ovf_a_shift`` is set (``Q - s >= 0``);
      ``a >= (D + ovf_d_round) >> ovf_d_shift`` (``a >= ceil(D / 2**ovf_d_shift)``) when
      ``ovf_d_shift`` is set; else ``ovf_any``: every ``a > 0`` overflows. It gives
      ``y = y_max`` for ``N >= 0`` and ``y_min`` for ``N < 0``.
    * Otherwise ``y = sign(N) * floor(dividend / D)``, the dividend ``a << dividend_shift``, or
      ``a >> -dividend_shift`` when it is negative; ``quotient_saturates``: a Q-bit quotient
      can exceed ``y_fmt`` and is clamped to ``[y_min, y_max]`` (``Q >= y_fmt.width``).
    """

    ovf_a_shift: int | None
    ovf_d_shift: int | None
    ovf_any: bool
    dividend_shift: int
    y_max: int
    y_min: int
    quotient_saturates: bool

    @property
    def ovf_d_round(self) -> int:
        """``2**ovf_d_shift - 1``, the rounding term of ``ceil(D / 2**ovf_d_shift)``."""
        return (1 << self.ovf_d_shift) - 1 if self.ovf_d_shift is not None else 0


def divider_cases(spec: DesignSpec) -> DividerCases:
    """The :class:`DividerCases` of *spec*'s divider."""
    s, qb = spec.div_shift, spec.div_quotient_bits
    # floor(a * 2**s / 2**Q) >= D  <=>  (a >> e) >= D for e = Q - s >= 0, else a >= ceil(D / 2**-e)
    e = qb - s
    a_shift = min(e, _MAX_RSHIFT) if e >= 0 else None
    d_shift = -e if e < 0 and -e < _MAX_CEIL_SHIFT else None
    y_fmt = spec.y_fmt
    return DividerCases(
        ovf_a_shift=a_shift,
        ovf_d_shift=d_shift,
        ovf_any=a_shift is None and d_shift is None,
        dividend_shift=s if s >= 0 else -min(-s, _MAX_RSHIFT),
        y_max=y_fmt.max_int,
        y_min=y_fmt.min_int,
        quotient_saturates=qb >= y_fmt.width,
    )


def _divider_prepare(spec: DesignSpec, n_sum: np.ndarray, d_sum: np.ndarray):
    cases = divider_cases(spec)
    n_sum = np.asarray(n_sum, dtype=np.int64)
    d_sum = np.asarray(d_sum, dtype=np.int64)
    if np.any(d_sum < 0):
        raise DataError("the divisor D must be >= 0")
    dz = d_sum == 0
    neg = n_sum < 0
    a = np.abs(n_sum)
    d = np.where(dz, 1, d_sum) if dz.any() else d_sum
    if cases.ovf_a_shift is not None:
        ovf = (a >> cases.ovf_a_shift) >= d
    elif cases.ovf_d_shift is not None:
        ovf = a >= ((d + cases.ovf_d_round) >> cases.ovf_d_shift)
    else:
        ovf = a > 0
    return cases, d, dz, neg, a, ovf


def _divider_finish(cases: DividerCases, q: np.ndarray, dz, neg, ovf) -> tuple[np.ndarray, np.ndarray]:
    y = np.where(neg, -q, q)
    if cases.quotient_saturates:
        y = np.clip(y, cases.y_min, cases.y_max)
    if ovf.any():
        y = np.where(ovf, np.where(neg, cases.y_min, cases.y_max), y)
    if dz.any():
        y = np.where(dz, 0, y)
    return y.astype(np.int64, copy=False), dz


def divider(spec: DesignSpec, n_sum: np.ndarray, d_sum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The restoring radix-2 divider: ``(y, dz)``, both ``(N,)``.

    ``D == 0``: ``y = 0``, ``dz = True``. Otherwise ``y = sign(N) * floor(|N| * 2**div_shift / D)``
    (truncation toward zero), computed one quotient bit per step for ``div_quotient_bits``
    steps exactly as the VHDL pipeline does: the partial remainder starts at
    ``dividend >> div_quotient_bits`` (a quotient that cannot fit saturates to ``y_fmt``),
    then each step shifts in the next dividend bit and subtracts ``D`` when it fits.
    """
    cases, d, dz, neg, a, ovf = _divider_prepare(spec, n_sum, d_sum)
    s, qb = spec.div_shift, spec.div_quotient_bits

    def dividend_bit(i: int) -> np.ndarray:
        p = i - s  # bit i of the dividend is bit p of |N|
        if p < 0 or p > 62:
            return np.zeros_like(a)
        return (a >> p) & 1

    # initial remainder: dividend >> qb (only meaningful where no overflow)
    p0 = qb - s
    if p0 >= 0:
        r = a >> min(p0, 63)
    else:
        r = np.where(ovf, 0, a << min(-p0, 62))
    r = np.where(ovf, 0, r)
    q = np.zeros_like(a)
    for i in range(qb - 1, -1, -1):
        r = (r << 1) | dividend_bit(i)
        ge = r >= d
        r = np.where(ge, r - d, r)
        q = (q << 1) | ge.astype(np.int64)
    return _divider_finish(cases, q, dz, neg, ovf)


def divider_fast(spec: DesignSpec, n_sum: np.ndarray, d_sum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same ``(y, dz)`` as :func:`divider`, by int64 long division in wide digits.

    Used by the fidelity sweep; equal to :func:`divider` for every input (tested).
    """
    cases, d, dz, neg, a, ovf = _divider_prepare(spec, n_sum, d_sum)
    s = spec.div_shift
    if ovf.any():
        a = np.where(ovf, 0, a)
    if s <= 0:
        q = (a >> -cases.dividend_shift) // d
    elif spec.div_dividend_bits <= 62:
        q = (a << s) // d
    else:
        digit = max(1, 62 - spec.d_fmt.width)
        q, r = np.divmod(a, d)
        left = s
        while left > 0:
            t = min(digit, left)
            r = r << t
            qd, r = np.divmod(r, d)
            q = (q << t) + qd
            left -= t
    return _divider_finish(cases, q, dz, neg, ovf)


def divisor(spec: DesignSpec, d_sum: np.ndarray) -> np.ndarray:
    """The divider's divisor: ``D`` (``wtaver``), or for ``wtsum`` (``y = N``) the constant 1.0
    of ``w_fmt`` (``spec.d_one``) where some rule fires and 0 where none does (so ``dz`` and
    :func:`dz_output` still tell that no rule fired)."""
    if spec.defuzz == "wtsum":
        return np.where(np.asarray(d_sum) == 0, 0, spec.d_one).astype(np.int64)
    return d_sum


def dz_output(spec: DesignSpec, core: int, y: np.ndarray, dz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where no rule fired (``dz``), core *core*'s ``spec.y_dz`` word (the midpoint of its output
    range, MATLAB's answer) in place of the divider's 0; *y* unchanged without ``y_dz``."""
    if spec.y_dz and dz.any():
        y = np.where(dz, spec.y_dz[core], y)
    return y, dz


def argmax(y: np.ndarray) -> np.ndarray:
    """Class ``1 + argmax_k y[:, k]`` (signed compare, ties to the lowest k), int64 ``(N,)``."""
    return np.argmax(np.asarray(y), axis=1).astype(np.int64) + 1


def argmax_cores(y_by_core: np.ndarray) -> np.ndarray:
    """:func:`argmax` of outputs laid out core by core, ``(K, N)`` (integer or float words).

    The class ``1 + argmax_k y_by_core[k]`` (ties to the lowest k), int64 ``(N,)``, computed row by
    row over contiguous rows (faster than a strided ``argmax`` over a short first axis).
    """
    best = np.array(y_by_core[0], copy=True)
    cls = np.ones(best.shape, dtype=np.int64)
    for k in range(1, len(y_by_core)):
        gt = y_by_core[k] > best
        cls[gt] = k + 1
        np.maximum(best, y_by_core[k], out=best)
    return cls


# ---- architectures -----------------------------------------------------------------------------
@dataclass(frozen=True)
class ArchStages:
    """The stage functions of one architecture (its :class:`dsgen.archs.Architecture` returns them)."""

    mf_rom: Callable[[DesignSpec, int, np.ndarray], np.ndarray]
    rule_product_stages: Callable[[DesignSpec, np.ndarray], tuple[np.ndarray, ...]]
    sum_of_products: Callable[..., np.ndarray]
    divider: Callable[[DesignSpec, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    argmax: Callable[[np.ndarray], np.ndarray]


def arch_stages(spec: DesignSpec) -> ArchStages:
    """The stage functions of ``spec.arch`` (its :mod:`dsgen.archs` entry's ``reference``)."""
    from dsgen import archs

    return archs.get(spec.arch).reference()


# ---- whole core and accelerator ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class CoreTrace:
    """Every stage of one core for N inputs (integer arrays, formats in the spec).

    ``products`` are ``p_2..p_n`` (``(N, R)`` each; empty for n = 1); ``w`` is ``(N, R)``;
    ``n``, ``d``, ``y`` are int64 ``(N,)``; ``dz`` is bool ``(N,)``; ``f`` the first-order
    consequents ``(N, R)`` (``None`` for zero order).
    """

    core: int
    mu: np.ndarray
    products: tuple[np.ndarray, ...]
    w: np.ndarray
    n: np.ndarray
    d: np.ndarray
    y: np.ndarray
    dz: np.ndarray
    f: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class AcceleratorTrace:
    """All cores for N inputs: ``y`` and ``dz`` are ``(N, K)``, ``cls`` is ``(N,)`` in 1..K."""

    codes: np.ndarray
    cores: tuple[CoreTrace, ...]
    y: np.ndarray
    dz: np.ndarray
    cls: np.ndarray


def anfis_core(
    spec: DesignSpec, core: int, codes: np.ndarray, *, check: bool = True, premises: CoreTrace | None = None
) -> CoreTrace:
    """Run core *core* (0-based) on *codes* ``(N, n)``; with *check*, assert every format holds.

    *premises*: the trace of another core of a spec with ``shared_premises`` on the same codes,
    whose MF words, products, ``w`` and ``D`` are this core's (computed once, as the hardware
    does: ``docs/datapath.md``, several outputs); only ``N``, the quotient (and ``f``) are computed.
    """
    if not 0 <= core < spec.n_cores:
        raise DataError(f"core {core} out of range 0..{spec.n_cores - 1}")
    st = arch_stages(spec)
    if premises is not None and not spec.shared_premises:
        raise DataError("premises of another core are only shared where the spec has shared_premises")
    if premises is not None:
        mu, products, w, d_sum = premises.mu, premises.products, premises.w, premises.d
    else:
        mu = st.mf_rom(spec, core, codes)
        products = st.rule_product_stages(spec, mu)
        w = or_complement(spec, products[-1] if products else mu[:, 0, np.asarray(spec.rule_mf)[:, 0]])
    v = consequents(spec, core, codes)
    n_sum = st.sum_of_products(spec, w, v)
    if premises is None:
        d_sum = st.sum_of_products(spec, w)
    y, dz = dz_output(spec, core, *st.divider(spec, n_sum, divisor(spec, d_sum)))
    if check:
        _check(spec.mu_fmt, mu, "mu")
        for k, (p, fmt) in enumerate(zip(products, spec.prod_fmts)):
            _check(fmt, p, f"product p{k + 2}")
        _check(spec.w_fmt, w, "w")
        if spec.f_fmt is not None:
            _check(spec.f_fmt, v, "f")
        _check(spec.n_fmt, n_sum, "N")
        _check(spec.d_fmt, d_sum, "D")
        _check(spec.y_fmt, y, "y")
    return CoreTrace(core, mu, products, w, n_sum, d_sum, y, dz, v if spec.is_linear else None)


def accelerator(spec: DesignSpec, codes: np.ndarray, *, check: bool = True) -> AcceleratorTrace:
    """Run every core on *codes* ``(N, n)`` and pick the class (``shared_premises``: one premise
    computation, core 0's, and K sums of products)."""
    codes = np.asarray(codes, dtype=np.int64)
    first = anfis_core(spec, 0, codes, check=check)
    shared = first if spec.shared_premises else None
    traces = (first,) + tuple(anfis_core(spec, k, codes, check=check, premises=shared) for k in range(1, spec.n_cores))
    y = np.stack([t.y for t in traces], axis=1)
    dz = np.stack([t.dz for t in traces], axis=1)
    return AcceleratorTrace(codes, traces, y, dz, arch_stages(spec).argmax(y))


def classify(spec: DesignSpec, x_raw: np.ndarray) -> AcceleratorTrace:
    """Raw features ``(N, n)`` -> normalize -> quantize -> :func:`accelerator`."""
    return accelerator(spec, quantize_inputs(spec, normalize(spec, x_raw)))


def y_to_float(spec: DesignSpec, y: np.ndarray) -> np.ndarray:
    """The real value of output words ``y`` (``y * 2**-F_y``)."""
    return np.asarray(y, dtype=np.float64) * 2.0**-spec.y_fmt.frac_bits


# ---- the code grid: the same integers, a block of code vectors at a time ----------------------
#: Largest exhaustive sweep of the code grid, in input bits (``2**24`` code vectors): the
#: fidelity sweep and the C model's exhaustive check.
MAX_SWEEP_BITS: int = 24
#: float64 holds every integer below ``2**53`` exactly.
_FLOAT_EXACT_BITS: int = 53
#: Codes of input ``n-2`` per vectorized piece of the last product stage (fits in cache).
_GRID_CHUNK_ROWS: int = 16


def sweep_fits(spec: DesignSpec) -> bool:
    """True when the whole code grid (``2**(n * Wx)`` vectors) is within :data:`MAX_SWEEP_BITS`."""
    return spec.n_inputs * spec.input_bits <= MAX_SWEEP_BITS


def check_sweep_fits(spec: DesignSpec) -> None:
    """Refuse an exhaustive sweep beyond :data:`MAX_SWEEP_BITS` (:class:`SpecError`)."""
    if not sweep_fits(spec):
        raise SpecError(
            f"an exhaustive sweep of 2**{spec.n_inputs * spec.input_bits} codes is too large "
            f"(at most 2**{MAX_SWEEP_BITS}); use fewer inputs or input_bits"
        )


def grid_layout(spec: DesignSpec) -> tuple[int, int]:
    """``(prefix inputs, inner inputs)`` of a grid block: the last ``inner = min(n, 2)`` inputs
    are enumerated in a block of ``2**(inner * Wx)`` consecutive code vectors."""
    inner = min(spec.n_inputs, 2)
    return spec.n_inputs - inner, inner


def _float_exact(spec: DesignSpec) -> bool:
    """True when float64 computes the last product stage, N and D of *spec* exactly.

    The last product before its shift has ``W_a + W_mu`` bits (``W_a`` the width of its
    operand ``p_{n-1}``, ``mu`` for n = 2); every partial sum of ``N`` and ``D`` is below
    ``2**(n_fmt.width - 1)`` (``n_fmt`` is the exact width ``W_w + W_c + ceil(log2 R)``).
    """
    n = spec.n_inputs
    if n > 1:
        operand = spec.prod_fmts[-2].width if n > 2 else spec.mu_fmt.width
        if operand + spec.mu_fmt.width > _FLOAT_EXACT_BITS:
            return False
    return max(spec.n_fmt.width, spec.d_fmt.width) <= _FLOAT_EXACT_BITS


def _check_paper_integers(spec: DesignSpec) -> None:
    """Refuse an architecture whose reference stages are not the paper's integers (:class:`SpecError`)."""
    st = arch_stages(spec)
    paper = (
        st.mf_rom is mf_rom
        and st.rule_product_stages is rule_product_stages
        and st.sum_of_products is sum_of_products
        and st.divider in (divider, divider_fast)
        and st.argmax is argmax
    )
    if not paper:
        raise SpecError(
            f"arch {spec.arch!r} has reference stages of its own: the grid evaluator computes the "
            f"paper datapath's integers only"
        )


@dataclass(frozen=True, eq=False)
class GridBlock:
    """Every core on one block of the code grid (``B`` code vectors), laid out core by core.

    ``n``, ``d``, ``y`` are int64 ``(K, B)``, ``dz`` bool ``(K, B)``, ``cls`` int64 ``(B,)`` in
    1..K; entry ``j`` is the code vector :meth:`GridEvaluator.codes` ``(prefix)[j]``.
    """

    prefix: tuple[int, ...]
    n: np.ndarray
    d: np.ndarray
    y: np.ndarray
    dz: np.ndarray
    cls: np.ndarray


class GridEvaluator:
    """The integer datapath of :func:`accelerator` on the code grid, one block at a time.

    A block is every code vector that starts with a fixed *prefix* of ``n_prefix`` codes (the
    earlier inputs); the last ``inner = min(n, 2)`` inputs are enumerated in index order (last
    input fastest), so the block of the ``b``-th prefix of :meth:`prefixes` holds the code
    vectors ``b * block_size .. (b + 1) * block_size - 1`` of the grid in index order.

    Every stage is the reference's: the spec's MF words, ``p_k = (p_{k-1} mu_k) >> s_k``,
    exact ``N`` and ``D``, :func:`divider_fast` (equal to :func:`divider`) and the argmax. The
    products of the prefix inputs are computed once per block; the last product stage and the
    sums are vectorized over the block: in float64 when that is exact (:func:`_float_exact`:
    the floor of the exactly scaled product is the shifted integer, and ``N``, ``D`` are one
    BLAS product), else in int64. The tables and buffers are prepared once per spec. A rule list
    (``docs/rules.md``), min AND, OR rules or first-order consequents have no grid structure to
    share: a block is the reference's stages. Equal to
    :func:`accelerator` on every code vector (tested), for every architecture whose reference
    stages are the paper's (``paper``, ``stream``, ``serial``; another is refused).

    Args:
        spec: the design spec.
        use_float: force the float64 (``True``, refused when not exact) or the int64 path
            (``False``); ``None``: float64 when exact.
    """

    def __init__(self, spec: DesignSpec, *, use_float: bool | None = None) -> None:
        _check_paper_integers(spec)
        exact = _float_exact(spec)
        if use_float and not exact:
            raise SpecError("float64 is not exact for this spec's last product stage, N or D")
        self.spec = spec
        self.n_prefix, self.inner = grid_layout(spec)
        self.n_codes = spec.code_max + 1
        self.block_size = self.n_codes**self.inner
        self.use_float = exact if use_float is None else use_float
        self._mf = spec.mf_rom_array()  # (K, n, m, Q)
        self._c = spec.c_rom_array()  # (K, R)
        # no shared grid structure (a rule list, min AND): the reference's stages on each block
        self._rule_list = not spec.is_grid or spec.and_method != "prod" or spec.is_linear or bool(spec.rule_connectives)
        if self.use_float and not self._rule_list:
            self._mf_last = self._mf[:, -1].astype(np.float64)  # (K, m, Q)
            ones = np.ones(spec.n_rules)
            self._sum_rows = np.stack([np.stack([c.astype(np.float64), ones]) for c in self._c])  # (K, 2, R)
            # one piece: the R products of _GRID_CHUNK_ROWS codes of input n-2 x every last code
            self._rows = min(_GRID_CHUNK_ROWS, self.n_codes) if self.inner == 2 else 1
            piece = self._rows * self.n_codes
            self._buf = np.empty(spec.n_rules * piece) if self.inner == 2 else np.empty(0)
            self._nd = np.empty(2 * piece)

    # ---- layout ---------------------------------------------------------------------------
    def prefixes(self) -> Iterator[tuple[int, ...]]:
        """Every prefix in block order (one empty prefix when ``n <= 2``)."""
        return itertools.product(range(self.n_codes), repeat=self.n_prefix)

    def _check_prefix(self, prefix: Sequence[int]) -> tuple[int, ...]:
        p = tuple(int(v) for v in prefix)
        if len(p) != self.n_prefix:
            raise DataError(f"expected {self.n_prefix} prefix codes, got {len(p)}")
        if any(not 0 <= v <= self.spec.code_max for v in p):
            raise DataError(f"prefix codes must lie in 0..{self.spec.code_max}, got {list(p)}")
        return p

    def codes(self, prefix: Sequence[int], index: np.ndarray | None = None) -> np.ndarray:
        """The code vectors ``(len(index), n)`` at the positions *index* (default: all) of the
        block of *prefix*."""
        p = self._check_prefix(prefix)
        idx = np.arange(self.block_size) if index is None else np.asarray(index, dtype=np.int64)
        tail = np.stack(np.unravel_index(idx, (self.n_codes,) * self.inner), axis=1)
        head = np.broadcast_to(np.asarray(p, dtype=np.int64), (len(idx), self.n_prefix))
        return np.concatenate([head, tail], axis=1).astype(np.int64)

    # ---- stages ---------------------------------------------------------------------------
    def _penultimate(self, core: int, prefix: tuple[int, ...]) -> np.ndarray:
        """``(m**(n-1), Q)``: the products ``p_{n-1}`` of the rules of inputs ``0..n-2`` (last
        fastest) for the codes *prefix* and every code of input ``n-2`` (n >= 2)."""
        T, shifts = self._mf[core], self.spec.prod_shifts
        if not prefix:
            return T[0]
        p = T[0, :, prefix[0]]
        for i in range(1, len(prefix)):
            p = (p[:, None] * T[i, :, prefix[i]][None, :]).reshape(-1) >> shifts[i - 1]
        i = self.n_prefix  # input n-2
        return ((p[:, None, None] * T[i][None]) >> shifts[i - 1]).reshape(-1, self.n_codes)

    def _sums_float(self, core: int, P: np.ndarray | None, n_out: np.ndarray, d_out: np.ndarray) -> None:
        Q, m, R = self.n_codes, self.spec.n_mfs, self.spec.n_rules
        S, T_last = self._sum_rows[core], self._mf_last[core]
        if P is None:  # n = 1: w = mu
            nd = S @ T_last
            n_out[:] = nd[0]
            d_out[:] = nd[1]
            return
        A = P.shape[0]
        Pf = P * 2.0 ** -self.spec.prod_shifts[-1]  # exact: a power-of-two scale of an integer < 2**53
        for r0 in range(0, Q, self._rows):
            r1 = min(Q, r0 + self._rows)
            size = (r1 - r0) * Q
            w = self._buf[: R * size].reshape(R, size)  # contiguous views of the one buffer
            nd = self._nd[: 2 * size].reshape(2, size)
            b = w.reshape(A, m, r1 - r0, Q)
            np.multiply(Pf[:, None, r0:r1, None], T_last[None, :, None, :], out=b)
            np.floor(w, out=w)
            np.matmul(S, w, out=nd)
            n_out[r0 * Q : r1 * Q] = nd[0]
            d_out[r0 * Q : r1 * Q] = nd[1]

    def _sums_int(self, core: int, P: np.ndarray | None, n_out: np.ndarray, d_out: np.ndarray) -> None:
        T_last = self._mf[core, -1]  # (m, Q)
        if P is None:  # n = 1: w = mu
            w = T_last
        else:
            Q = self.n_codes
            w = np.multiply(P[:, None, :, None], T_last[None, :, None, :])
            np.right_shift(w, self.spec.prod_shifts[-1], out=w)
            w = w.reshape(self.spec.n_rules, Q * Q)
        # exact sums, rule by rule over contiguous rows (faster than an int64 matmul)
        c = self._c[core]
        n_out[:] = 0
        d_out[:] = 0
        for r in range(w.shape[0]):
            n_out += c[r] * w[r]
            d_out += w[r]

    def sums(
        self, core: int, prefix: Sequence[int], n_out: np.ndarray | None = None, d_out: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact ``N`` and ``D`` of core *core* on the block of *prefix*, int64 ``(block_size,)``
        each (written into *n_out*, *d_out* when given)."""
        if not 0 <= core < self.spec.n_cores:
            raise DataError(f"core {core} out of range 0..{self.spec.n_cores - 1}")
        p = self._check_prefix(prefix)
        B = self.block_size
        n_out = np.empty(B, dtype=np.int64) if n_out is None else n_out
        d_out = np.empty(B, dtype=np.int64) if d_out is None else d_out
        if self._rule_list:
            codes = self.codes(p)
            w = rule_product(self.spec, mf_rom(self.spec, core, codes))
            n_out[:] = sum_of_products(self.spec, w, consequents(self.spec, core, codes))
            d_out[:] = sum_of_products(self.spec, w)
            return n_out, d_out
        P = self._penultimate(core, p) if self.inner == 2 else None
        (self._sums_float if self.use_float else self._sums_int)(core, P, n_out, d_out)
        return n_out, d_out

    def block(self, prefix: Sequence[int]) -> GridBlock:
        """Every core on the block of *prefix*: N, D, y, dz and the class (:class:`GridBlock`)."""
        p = self._check_prefix(prefix)
        K, B = self.spec.n_cores, self.block_size
        n_sum = np.empty((K, B), dtype=np.int64)
        d_sum = np.empty((K, B), dtype=np.int64)
        for k in range(K):
            self.sums(k, p, n_sum[k], d_sum[k])
        y, dz = divider_fast(self.spec, n_sum, divisor(self.spec, d_sum))
        if self.spec.y_dz:
            y = np.stack([dz_output(self.spec, k, y[k], dz[k])[0] for k in range(K)])
        return GridBlock(p, n_sum, d_sum, y, dz, argmax_cores(y))


def evaluate_grid(spec: DesignSpec, prefix: Sequence[int]) -> GridBlock:
    """:meth:`GridEvaluator.block` of one block (a sweep keeps one :class:`GridEvaluator`)."""
    return GridEvaluator(spec).block(prefix)
