"""The bit-accurate integer reference of the accelerator, one function per hardware stage.

Every function is named after the VHDL entity it models, reads its widths, shifts and tables
from the :class:`~dsgen.spec.design.DesignSpec` only, and works on integer numpy arrays
vectorized over many inputs (leading axis ``N``). The VHDL testbench and the C code are
checked bit for bit against these functions. The arithmetic is ``docs/datapath.md``.

Stages (arch ``paper``)::

    quantize_inputs  x in [0,1]            -> codes      (N, n)       PS side (C)
    mf_rom           codes                 -> mu         (N, n, m)
    rule_product     mu                    -> w          (N, R)       (stages p_2..p_n)
    sum_of_products  w, c / w, 1           -> N, D       (N,)
    divider          N, D                  -> y, dz      (N,)
    argmax           y of all cores        -> class      (N,) in 1..K

Cores are numbered ``core = 0..K-1`` (cluster ``core + 1``), like the OUTPUT_k registers.
All values stay within int64: the spec guarantees ``N`` fits 63 bits and the divider is a
restoring divider whose partial remainder never exceeds ``2 D``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dsgen.errors import DataError, SpecError
from dsgen.spec.design import DesignSpec
from dsgen.spec.fixed import FixFormat

__all__ = [
    "CoreTrace", "AcceleratorTrace", "ArchStages", "arch_stages",
    "normalize", "quantize_inputs", "mf_rom", "rule_product_stages", "rule_product",
    "sum_of_products", "divider", "divider_fast", "argmax", "anfis_core", "accelerator", "classify",
]


def _check(fmt: FixFormat, values: np.ndarray, what: str) -> None:
    if not fmt.fits(values):
        raise OverflowError(f"{what} leaves its format {fmt}: [{values.min()}, {values.max()}] "
                            f"not within [{fmt.min_int}, {fmt.max_int}] (a range-analysis bug)")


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
    q = np.floor(x * float(spec.code_max) + 0.5)
    return np.clip(q, 0, spec.code_max).astype(np.int64)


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
    """The product stages ``p_2..p_n`` (each ``(N, R)``): ``p_k = (p_{k-1} * mu_k) >> shift_k``."""
    idx = np.asarray(spec.rule_mf)
    p = mu[:, 0, idx[:, 0]]
    out = []
    for k in range(1, spec.n_inputs):
        p = (p * mu[:, k, idx[:, k]]) >> spec.prod_shifts[k - 1]
        out.append(p)
    return tuple(out)


def rule_product(spec: DesignSpec, mu: np.ndarray) -> np.ndarray:
    """Rule weights ``w`` ``(N, R)``: the last product stage (``mu_{1,j_1}`` for n = 1)."""
    stages = rule_product_stages(spec, mu)
    if stages:
        return stages[-1]
    return mu[:, 0, np.asarray(spec.rule_mf)[:, 0]]


def sum_of_products(spec: DesignSpec, u: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
    """Exact ``sum_r u_r v_r`` per row (``v=None``: ``v_r = 1``, the D module), int64 ``(N,)``.

    With ``u = w`` and ``v = c_rom[core]`` this is ``N``; with ``v = None`` it is ``D``. The
    sums are exact, so the module's halving order does not change the result.
    """
    u = np.asarray(u, dtype=np.int64)
    if u.ndim != 2 or u.shape[1] != spec.n_rules:
        raise DataError(f"u must have shape (N, {spec.n_rules}), got {u.shape}")
    if v is None:
        return u.sum(axis=1)
    return u @ np.asarray(v, dtype=np.int64)


def _divider_prepare(spec: DesignSpec, n_sum: np.ndarray, d_sum: np.ndarray):
    n_sum = np.asarray(n_sum, dtype=np.int64)
    d_sum = np.asarray(d_sum, dtype=np.int64)
    if np.any(d_sum < 0):
        raise DataError("the divisor D must be >= 0")
    dz = d_sum == 0
    neg = n_sum < 0
    a = np.abs(n_sum)
    d = np.where(dz, 1, d_sum) if dz.any() else d_sum
    # Overflow: quotient >= 2**qb  <=>  floor(dividend / 2**qb) >= D, with dividend = a * 2**s
    # (a >> -s if s < 0), i.e. (a >> e) >= D for e = qb - s >= 0, else a >= ceil(D / 2**-e).
    e = spec.div_quotient_bits - spec.div_shift
    if e >= 0:
        ovf = (a >> min(e, 63)) >= d
    else:
        ovf = a >= ((d + (1 << -e) - 1) >> -e) if -e < 62 else a > 0
    return n_sum, d, dz, neg, a, ovf


def _divider_finish(spec: DesignSpec, q: np.ndarray, dz, neg, ovf) -> tuple[np.ndarray, np.ndarray]:
    y_fmt = spec.y_fmt
    y = np.where(neg, -q, q)
    if spec.div_quotient_bits >= y_fmt.width - 1:  # a Q-bit quotient can exceed y_fmt: saturate
        y = np.clip(y, y_fmt.min_int, y_fmt.max_int)
    if ovf.any():
        y = np.where(ovf, np.where(neg, y_fmt.min_int, y_fmt.max_int), y)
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
    n_sum, d, dz, neg, a, ovf = _divider_prepare(spec, n_sum, d_sum)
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
    return _divider_finish(spec, q, dz, neg, ovf)


def divider_fast(spec: DesignSpec, n_sum: np.ndarray, d_sum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same ``(y, dz)`` as :func:`divider`, by int64 long division in wide digits.

    Used by the fidelity sweep; equal to :func:`divider` for every input (tested).
    """
    n_sum, d, dz, neg, a, ovf = _divider_prepare(spec, n_sum, d_sum)
    s = spec.div_shift
    if ovf.any():
        a = np.where(ovf, 0, a)
    if s <= 0:
        q = (a >> min(-s, 63)) // d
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
    return _divider_finish(spec, q, dz, neg, ovf)


def argmax(y: np.ndarray) -> np.ndarray:
    """Class ``1 + argmax_k y[:, k]`` (signed compare, ties to the lowest k), int64 ``(N,)``."""
    return np.argmax(np.asarray(y), axis=1).astype(np.int64) + 1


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
    ``n``, ``d``, ``y`` are int64 ``(N,)``; ``dz`` is bool ``(N,)``.
    """

    core: int
    mu: np.ndarray
    products: tuple[np.ndarray, ...]
    w: np.ndarray
    n: np.ndarray
    d: np.ndarray
    y: np.ndarray
    dz: np.ndarray


@dataclass(frozen=True, eq=False)
class AcceleratorTrace:
    """All cores for N inputs: ``y`` and ``dz`` are ``(N, K)``, ``cls`` is ``(N,)`` in 1..K."""

    codes: np.ndarray
    cores: tuple[CoreTrace, ...]
    y: np.ndarray
    dz: np.ndarray
    cls: np.ndarray


def anfis_core(spec: DesignSpec, core: int, codes: np.ndarray, *, check: bool = True) -> CoreTrace:
    """Run core *core* (0-based) on *codes* ``(N, n)``; with *check*, assert every format holds."""
    if not 0 <= core < spec.n_cores:
        raise DataError(f"core {core} out of range 0..{spec.n_cores - 1}")
    st = arch_stages(spec)
    mu = st.mf_rom(spec, core, codes)
    products = st.rule_product_stages(spec, mu)
    w = products[-1] if products else mu[:, 0, np.asarray(spec.rule_mf)[:, 0]]
    n_sum = st.sum_of_products(spec, w, spec.c_rom_array()[core])
    d_sum = st.sum_of_products(spec, w)
    y, dz = st.divider(spec, n_sum, d_sum)
    if check:
        _check(spec.mu_fmt, mu, "mu")
        for k, (p, fmt) in enumerate(zip(products, spec.prod_fmts)):
            _check(fmt, p, f"product p{k + 2}")
        _check(spec.w_fmt, w, "w")
        _check(spec.n_fmt, n_sum, "N")
        _check(spec.d_fmt, d_sum, "D")
        _check(spec.y_fmt, y, "y")
    return CoreTrace(core, mu, products, w, n_sum, d_sum, y, dz)


def accelerator(spec: DesignSpec, codes: np.ndarray, *, check: bool = True) -> AcceleratorTrace:
    """Run every core on *codes* ``(N, n)`` and pick the class."""
    codes = np.asarray(codes, dtype=np.int64)
    traces = tuple(anfis_core(spec, k, codes, check=check) for k in range(spec.n_cores))
    y = np.stack([t.y for t in traces], axis=1)
    dz = np.stack([t.dz for t in traces], axis=1)
    return AcceleratorTrace(codes, traces, y, dz, arch_stages(spec).argmax(y))


def classify(spec: DesignSpec, x_raw: np.ndarray) -> AcceleratorTrace:
    """Raw features ``(N, n)`` -> normalize -> quantize -> :func:`accelerator`."""
    return accelerator(spec, quantize_inputs(spec, normalize(spec, x_raw)))


def y_to_float(spec: DesignSpec, y: np.ndarray) -> np.ndarray:
    """The real value of output words ``y`` (``y * 2**-F_y``)."""
    return np.asarray(y, dtype=np.float64) * 2.0**-spec.y_fmt.frac_bits
