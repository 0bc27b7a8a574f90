"""Range analysis: derive every fixed-point format from the actual model, so nothing overflows.

Each function takes the model's integer tables (or consequents) and the options, and returns
formats that provably hold every value the datapath can produce; an explicit option that
could overflow, or whose multiplier operands exceed the DSP ports, raises a
:class:`~dsgen.errors.SpecError` naming the option and the safe limit.

The reasoning for each stage is in ``docs/datapath.md``; in short:

* mu: unsigned ``mu_bits`` <= DSP B port - 1 (17 for DSP48E1), ``F_mu = mu_frac``.
* products ``p_k = (p_{k-1} * mu_k) >> s_k``: all values are non-negative and the maps are
  monotonic, so the largest ``p_k`` of a rule is computed exactly from the largest table
  words; ``s_k`` is the smallest shift that keeps it within ``prod_bits`` (<= DSP A port - 1).
* c: signed ``c_bits``, integer bits from max|c| (consequents may lie far outside [0, 1]).
* N, D: exact sums, ``W_w + W_c + ceil(log2 R)`` and ``W_w + ceil(log2 R)`` bits.
* y: ``N / D`` is a weighted average of the ``c_r``, so ``|y| <= max|c|``; ``F_y`` is the
  largest that keeps ``max|c_int| * 2**(F_y - F_c)`` within ``y_bits``.
* min D: ``D`` is separable before truncation, ``D(q) = prod_i sum_j mu_ij(q_i)``, so its
  minimum over all codes is the product of per-input minima; the truncation of the product
  stages loses less than a bound ``L`` per rule, giving ``d_min_bound``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np

from dsgen.anfis.params import AnfisParams, rule_mf_indices
from dsgen.errors import SpecError
from dsgen.quantized.design import ZERO_TABLE, stage_op
from dsgen.quantized.fixed import DATAPATH_RULES, FixFormat, FixRound
from dsgen.quantized.options import SpecOptions

#: Widest integer the reference's int64 hot path may hold (sign bit excluded).
INT64_BITS: int = 63


def code_values(input_bits: int) -> np.ndarray:
    """The real value ``q / (2**Wx - 1)`` of every code ``q`` (float64, ``2**Wx`` entries)."""
    return np.arange(1 << input_bits, dtype=np.float64) / float((1 << input_bits) - 1)


_MU_ROUND: FixRound = DATAPATH_RULES["mu_rounding"]  # type: ignore[assignment]
_C_ROUND: FixRound = DATAPATH_RULES["c_rounding"]  # type: ignore[assignment]


# ---- membership degrees ------------------------------------------------------------------
def choose_mu_format(options: SpecOptions) -> FixFormat:
    """Unsigned mu format: ``(0, mu_bits - mu_frac, mu_frac)``, default ``(0, 0, 17)``."""
    limit = options.dsp_b_bits - 1
    bits = limit if options.mu_bits is None else options.mu_bits
    if bits > limit:
        raise SpecError(
            f"option mu_bits={bits} exceeds the DSP multiplier B port "
            f"({options.dsp_b_bits} bits signed: unsigned <= {limit}); use mu_bits <= {limit}"
        )
    if bits > options.dsp_a_bits - 1:
        raise SpecError(f"option mu_bits={bits} exceeds the DSP A port (unsigned <= {options.dsp_a_bits - 1})")
    frac = bits if options.mu_frac is None else options.mu_frac
    if frac > bits:
        raise SpecError(
            f"option mu_frac={frac} > mu_bits={bits}: mu up to 1.0 would need negative "
            f"integer bits; use mu_frac <= {bits}"
        )
    if frac < 1:
        raise SpecError(f"option mu_frac={frac}: at least 1 fractional bit is needed")
    return FixFormat(0, bits - frac, frac)


def mu_tables(
    params: AnfisParams, input_bits: int, mu_fmt: FixFormat, normalize: str = "fit", fit_candidates: int = 1024
) -> np.ndarray:
    """``(n, m, 2**Wx)`` int64 ROM words of the MFs of *params* at ``x_q = q / (2**Wx - 1)``.

    The MFs may be of any MATLAB type (``params.membership``: the bells ``a, b, e`` of dsgen's
    trainer, or ``params.mfs`` from :mod:`dsgen.fis.mf`); the words depend only on the degrees.

    ``normalize="none"``: ``T_ij[q] = clamp(round_half_up(mu_ij(x_q) * 2**F_mu), 0, max_int)``.
    ``normalize="max"``: ``T_ij[q] = round_half_up(mu_ij(x_q) / max_j' mu_ij'(x_q) * max_int)``
    (0 where every MF of the input is 0): the largest word of every input and code is full
    scale. A common factor per input and code cancels in ``y = N / D``, so the output is the
    same function, but small memberships keep their relative precision and ``D`` stays large.
    ``normalize="fit"``: as ``"max"``, but the full-scale value ``s`` of each input and code is
    the integer among ``max_int, max_int - 1, ..., max_int - fit_candidates + 1`` whose words
    ``rel * s`` lie closest to integers (least sum of squared rounding residuals, ties to the
    largest ``s``): the ratios between the words, which are all that ``y`` depends on, are
    then represented far more exactly than by rounding at one fixed scale.
    """
    x = code_values(input_bits)
    with np.errstate(over="ignore"):  # |z|**(2b) overflowing to inf is mu = 0
        mu = params.membership(np.repeat(x[:, None], params.n_inputs, axis=1))  # (Q, n, m)
    if normalize not in ("fit", "max", "none"):
        raise SpecError(f"option mu_normalize={normalize!r}: expected 'fit', 'max' or 'none'")
    t = np.stack([_words(mu[:, i, :], mu_fmt, normalize, fit_candidates) for i in range(mu.shape[1])], axis=1)
    return np.ascontiguousarray(t.transpose(1, 2, 0))


def factor_tables(
    params: AnfisParams,
    input_tables: Sequence[Sequence[int]],
    input_bits: int,
    mu_fmt: FixFormat,
    normalize: str = "fit",
    fit_candidates: int = 1024,
    table_weights: Sequence[Sequence[float]] = (),
) -> list[np.ndarray]:
    """The ROM words of the factor tables of a rule list (``docs/rules.md``): per input ``i`` a
    ``(len(input_tables[i]), 2**Wx)`` int64 array, table ``j`` the MF ``j``, ``-j`` its NOT
    ``1 - mu_j``, ``0`` the ONE ``mu = 1``; normalized together per input and code as
    :func:`mu_tables` normalizes an input's MFs (so the common factor still cancels in ``N / D``:
    every rule has one factor of every input). *table_weights* ``[i][t]`` (default all 1): a
    constant factor of a table (a rule weight), applied to its normalized degrees before
    rounding; the normalization is that of the input's distinct unweighted tables."""
    if normalize not in ("fit", "max", "none"):
        raise SpecError(f"option mu_normalize={normalize!r}: expected 'fit', 'max' or 'none'")
    x = code_values(input_bits)
    with np.errstate(over="ignore"):
        mu = params.membership(np.repeat(x[:, None], params.n_inputs, axis=1))  # (Q, n, M)
    out = []
    for i, names in enumerate(input_tables):
        sources = list(dict.fromkeys(names))  # a weighted copy of a table is normalized as the table
        cols = [_factor(mu[:, i], j, len(x)) for j in sources]
        rel, scale = _scaled(np.stack(cols, axis=1), mu_fmt, normalize, fit_candidates)
        if len(sources) != len(names):
            rel = rel[:, [sources.index(j) for j in names]]
        if table_weights:
            rel = rel * np.asarray(table_weights[i], dtype=np.float64)[None, :]
        words = np.clip(_MU_ROUND.to_int(rel * scale), 0, mu_fmt.max_int)
        out.append(np.ascontiguousarray(words.T))
    return out


def _factor(mu: np.ndarray, name: int, q: int) -> np.ndarray:
    """The degrees ``(Q,)`` of table *name* of one input (``mu`` ``(Q, M)``): MF ``j``, NOT ``-j``,
    ONE ``0``, ZERO :data:`~dsgen.quantized.design.ZERO_TABLE`."""
    if name == ZERO_TABLE:
        return np.zeros(q)
    if name > 0:
        return mu[:, name - 1]
    return 1.0 - mu[:, -name - 1] if name < 0 else np.ones(q)


def _scaled(mu: np.ndarray, mu_fmt: FixFormat, normalize: str, fit_candidates: int) -> tuple[np.ndarray, np.ndarray]:
    """``(rel, scale)`` of the degrees *mu* ``(Q, t)`` of one input: its words are
    ``round(rel * scale)`` (:func:`mu_tables`; ``scale`` broadcasts over the tables)."""
    if normalize == "none":
        return mu, np.array(2.0**mu_fmt.frac_bits)
    mx = mu.max(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(mx > 0, mu / np.where(mx > 0, mx, 1.0), 0.0)
    if normalize == "max":
        return rel, np.array(float(mu_fmt.max_int))
    return rel, _best_scales(rel, mu_fmt.max_int, fit_candidates)[:, None]  # (Q, 1)


def _words(mu: np.ndarray, mu_fmt: FixFormat, normalize: str, fit_candidates: int) -> np.ndarray:
    """``(Q, t)`` int64 words of the degrees *mu* ``(Q, t)`` of one input (:func:`mu_tables`)."""
    rel, scale = _scaled(mu, mu_fmt, normalize, fit_candidates)
    return np.clip(_MU_ROUND.to_int(rel * scale), 0, mu_fmt.max_int)


def _best_scales(rel: np.ndarray, max_int: int, n_candidates: int) -> np.ndarray:
    """Per row of *rel* ``(Q, m)`` (largest entry 1), the integer scale ``s <= max_int`` among
    the top *n_candidates* whose words ``rel * s`` are closest to integers (least sum of
    squared rounding residuals; ties to the largest ``s``)."""
    n_cand = max(1, min(n_candidates, (max_int + 1) // 2))
    cand = (max_int - np.arange(n_cand)).astype(np.float64)  # descending
    cost = np.zeros((rel.shape[0], n_cand))
    for j in range(rel.shape[1]):  # fixed summation order: byte-stable on every machine
        v = rel[:, j, None] * cand[None, :]
        cost += (v - np.floor(v + 0.5)) ** 2
    return cand[np.argmin(cost, axis=1)]


# ---- consequents ---------------------------------------------------------------------------
#: Fewest integer bits of ``c_fmt`` (negative: all consequents well below 1 gain fraction bits).
C_MIN_INT_BITS: int = -8


def choose_c_format(max_abs_c: float, options: SpecOptions) -> FixFormat:
    """Signed ``c_bits`` format with the fewest integer bits that hold every rounded ``c``."""
    bits = options.c_bits
    if bits > options.dsp_b_bits:
        raise SpecError(
            f"option c_bits={bits} exceeds the DSP multiplier B port "
            f"({options.dsp_b_bits} bits signed); use c_bits <= {options.dsp_b_bits}"
        )
    top = (1 << (bits - 1)) - 1

    def fits(i: int) -> bool:
        return int(_C_ROUND.to_int(np.array(max_abs_c * 2.0 ** (bits - 1 - i)))) <= top

    # the fewest integer bits: start just below log2(max|c|) and step up until the rounded
    # largest consequent fits (rounding can carry into the next power of two)
    safe = C_MIN_INT_BITS if max_abs_c == 0 else max(C_MIN_INT_BITS, math.frexp(max_abs_c)[1] - 1)
    while not fits(safe):
        safe += 1
    if options.c_int_bits is None:
        return FixFormat(1, safe, bits - 1 - safe)
    if options.c_int_bits < safe:
        raise SpecError(
            f"option c_int_bits={options.c_int_bits} cannot hold max|c| = {max_abs_c:g}; "
            f"the minimum safe value is {safe}"
        )
    if options.c_int_bits > bits - 1 + 64:
        raise SpecError(f"option c_int_bits={options.c_int_bits} leaves too few fractional bits")
    return FixFormat(1, options.c_int_bits, bits - 1 - options.c_int_bits)


def quantize_consequents(c: np.ndarray, c_fmt: FixFormat) -> np.ndarray:
    """``round_half_away(c * 2**F_c)`` as int64, checked against ``c_fmt``."""
    q = _C_ROUND.to_int(np.asarray(c, dtype=np.float64) * 2.0**c_fmt.frac_bits)
    if not c_fmt.fits(q):
        raise SpecError(f"consequents do not fit c_fmt {c_fmt}")
    return q


# ---- first-order consequents -----------------------------------------------------------------
@dataclass(frozen=True)
class LinearPlan:
    """The quantized first-order consequents ``f_r = q_r + sum_i p_ri * code_i`` (``docs/datapath.md``,
    first-order consequents): every coefficient a word of ``c_fmt``, ``f`` exact in ``f_fmt``."""

    c_fmt: FixFormat
    f_fmt: FixFormat
    q_int: np.ndarray
    """``(K, R)``: the constant terms ``q'_r = c_r`` (the unit axes' constant) in ``c_fmt``."""
    p_int: np.ndarray
    """``(K, R, n)``: the coefficients per code ``p'_ri = p_unit_ri / (2**Wx - 1)`` in ``c_fmt``."""
    f_abs_max: tuple[int, ...]
    """Largest ``|f_r|`` per rule over every code and core (exact, in ``f_fmt`` LSBs)."""


def _bits(v: int) -> int:
    return max(1, int(v).bit_length())


def linear_range(q: np.ndarray, p: np.ndarray, code_max: float) -> tuple[np.ndarray, np.ndarray]:
    """``(lowest, highest)`` of ``q_r + sum_i p_ri * code_i`` over codes ``0..code_max`` (exact for
    integer arrays; *q* ``(..., R)``, *p* ``(..., R, n)``): a linear form takes its extremes at the
    corners, every term on its own. Any partial sum lies in the same interval."""
    t = p * code_max
    return q + np.minimum(t, 0).sum(axis=-1), q + np.maximum(t, 0).sum(axis=-1)


#: Fraction bits of first-order coefficients beyond the zero-order precision of ``max|f|``, as far
#: as ``N`` stays within :data:`INT64_BITS`: a first-order fit can cancel large terms (``|y|`` far
#: below ``max|f|`` over the codes' box), and the output keeps its precision down to ``2**-8 max|f|``.
LIN_GUARD_BITS: int = 8


def plan_linear(cores: Sequence[AnfisParams], options: SpecOptions, max_f_width: int = INT64_BITS) -> LinearPlan:
    """Formats and words of first-order consequents. ``F_c`` is the fraction of the ``c_bits``
    format of ``max|f|`` (:func:`choose_c_format`, as a zero-order consequent of that size) plus
    ``Wx``, so a coefficient per code (``p_unit / (2**Wx - 1)``) keeps the relative precision of a
    zero-order consequent (``|f_int - f * 2**F_c| <= (1 + n (2**Wx - 1)) / 2`` LSBs), plus up to
    :data:`LIN_GUARD_BITS` while ``f_fmt`` stays within *max_f_width* bits (``N``'s 63-bit limit).
    ``c_fmt`` is as wide as the largest rounded coefficient, ``f_fmt`` as the exact largest ``|f|``."""
    code_max = float((1 << options.input_bits) - 1)
    q = np.stack([np.asarray(p.c, dtype=np.float64) for p in cores])  # (K, R)
    pc = np.stack([np.asarray(p.p, dtype=np.float64) for p in cores]) / code_max  # (K, R, n)
    lo, hi = linear_range(q, pc, code_max)
    base = choose_c_format(max(float(np.max(np.abs(lo))), float(np.max(np.abs(hi)))), options)
    # f_fmt is about 1 + I_base + F (a bit more after rounding): the guard bits that fit
    guard = max(0, min(LIN_GUARD_BITS, max_f_width - 2 - base.int_bits - base.frac_bits - options.input_bits))
    frac = base.frac_bits + options.input_bits + guard
    q_int = _C_ROUND.to_int(q * 2.0**frac)
    p_int = _C_ROUND.to_int(pc * 2.0**frac)
    coef_max = max(int(np.max(np.abs(q_int))), int(np.max(np.abs(p_int))))
    c_fmt = FixFormat(1, _bits(coef_max) - frac, frac)
    f_lo, f_hi = linear_range(q_int.astype(object), p_int.astype(object), int(code_max))
    f_abs = np.maximum(np.abs(f_lo), np.abs(f_hi)).max(axis=0)  # (R,) python ints
    f_fmt = FixFormat(1, _bits(max(int(v) for v in f_abs)) - frac, frac)
    return LinearPlan(c_fmt, f_fmt, q_int, p_int, tuple(int(v) for v in f_abs))


# ---- rule products --------------------------------------------------------------------------
@dataclass(frozen=True)
class ProductPlan:
    """Formats and shifts of the rule-product stages ``p_2..p_n`` and of ``w``."""

    prod_fmts: tuple[FixFormat, ...]
    prod_shifts: tuple[int, ...]
    w_fmt: FixFormat
    w_max: tuple[int, ...]
    """Largest ``w_r`` per rule over all cores and codes (exact)."""
    loss_bound: Fraction
    """Upper bound of ``w_exact - w`` per rule, in w LSBs, from the floor of each stage."""


def plan_products(
    table_max: np.ndarray, mu_fmt: FixFormat, options: SpecOptions, rules: np.ndarray | None = None
) -> ProductPlan:
    """Size the product stages from ``table_max`` ``(K, n, m)``, the largest word of each ROM,
    for the rules *rules* ``(R, n)`` (the table of each input in each rule; ``None``: the grid)."""
    K, n, m = table_max.shape
    limit = options.dsp_a_bits - 1
    n_stages = n - 1
    if isinstance(options.prod_bits, tuple):
        if len(options.prod_bits) != n_stages:
            raise SpecError(
                f"option prod_bits has {len(options.prod_bits)} entries; {n_stages} product stages need {n_stages}"
            )
        widths = options.prod_bits
    else:
        widths = (limit if options.prod_bits is None else options.prod_bits,) * n_stages
    for k, wbits in enumerate(widths):
        if wbits > limit:
            raise SpecError(
                f"option prod_bits={wbits} (stage p{k + 2}) exceeds the DSP multiplier A port "
                f"({options.dsp_a_bits} bits signed: unsigned <= {limit}); use prod_bits <= {limit}"
            )
    if options.prod_shifts is not None and len(options.prod_shifts) != n_stages:
        raise SpecError(
            f"option prod_shifts has {len(options.prod_shifts)} entries; {n_stages} product stages need {n_stages}"
        )
    if n == 1 and mu_fmt.width > limit:
        raise SpecError(f"mu width {mu_fmt.width} exceeds the DSP A port for w (unsigned <= {limit})")

    idx = rule_mf_indices(n, m) if rules is None else np.asarray(rules)
    R = len(idx)
    tmax = [[[int(table_max[c, i, j]) for j in range(m)] for i in range(n)] for c in range(K)]
    # p_max[c][r]: largest p_k of rule r in core c (exact Python ints; monotone maps).
    p_max = [[tmax[c][0][idx[r, 0]] for r in range(R)] for c in range(K)]
    frac = mu_fmt.frac_bits
    g_tmax = max(max(max(row) for row in t) for t in tmax) if K else 0
    loss = Fraction(0)
    fmts: list[FixFormat] = []
    shifts: list[int] = []
    for k in range(1, n):
        raw = [[p_max[c][r] * tmax[c][k][idx[r, k]] for r in range(R)] for c in range(K)]
        raw_max = max(max(row) for row in raw)
        if raw_max.bit_length() > INT64_BITS:
            raise SpecError(
                f"product stage p{k + 1} needs {raw_max.bit_length()} bits before its shift "
                f"(> {INT64_BITS}); reduce mu_bits or prod_bits"
            )
        min_shift = max(0, raw_max.bit_length() - widths[k - 1])
        if options.prod_shifts is None:
            s = min_shift
        else:
            s = options.prod_shifts[k - 1]
            if s < min_shift:
                raise SpecError(
                    f"option prod_shifts[{k - 1}]={s} lets stage p{k + 1} reach "
                    f"{(raw_max >> s).bit_length()} bits > {widths[k - 1]}; "
                    f"the minimum safe shift is {min_shift}"
                )
        p_max = [[v >> s for v in row] for row in raw]
        width = max(1, max(max(row) for row in p_max).bit_length())
        frac = frac + mu_fmt.frac_bits - s
        fmts.append(FixFormat(0, width - frac, frac))
        shifts.append(s)
        loss = loss * Fraction(g_tmax, 1 << s) + (1 if s > 0 else 0)
    w_fmt = fmts[-1] if fmts else mu_fmt
    w_max = tuple(max(p_max[c][r] for c in range(K)) for r in range(R))
    return ProductPlan(tuple(fmts), tuple(shifts), w_fmt, w_max, loss)


def plan_min(table_max: np.ndarray, mu_fmt: FixFormat, rules: np.ndarray | None = None) -> ProductPlan:
    """The stages of min AND (``p_k = min(p_{k-1}, mu_k)``): every stage ``mu_fmt``, no shift,
    no truncation loss; ``w_max`` the least of each rule's largest table words."""
    K, n, m = table_max.shape
    idx = rule_mf_indices(n, m) if rules is None else np.asarray(rules)
    w_max = tuple(
        max(min(int(table_max[c, i, idx[r, i]]) for i in range(n)) for c in range(K)) for r in range(len(idx))
    )
    return ProductPlan((mu_fmt,) * (n - 1), (0,) * (n - 1), mu_fmt, w_max, Fraction(0))


def rule_chains(
    words: np.ndarray,
    mu_fmt: FixFormat,
    ops: Sequence[str],
    rules: np.ndarray | None,
    complement: Sequence[int] | None = None,
) -> np.ndarray:
    """``(K, R)`` python ints: each rule's stages (:func:`~dsgen.quantized.design.stage_op`, shift
    ``F_mu``) applied to one word per table, *words* ``(K, n, m)``. Every op is non-decreasing in
    both operands, so the tables' largest words give each rule's largest last stage, their least
    words its least. *complement* ``[r]``: ``V_r - p_n`` for a probor rule (``V_r > 0``)."""
    K, n, m = words.shape
    idx = rule_mf_indices(n, m) if rules is None else np.asarray(rules)
    w = words[:, 0, idx[:, 0]].astype(object)
    for i in range(1, n):
        t = words[:, i, idx[:, i]].astype(object)
        w = np.stack(
            [
                np.asarray([stage_op(op, w[c, r], t[c, r], mu_fmt.frac_bits) for r, op in enumerate(ops)])
                for c in range(K)
            ]
        ).astype(object)
    if complement is not None:
        top = np.asarray(complement, dtype=object)
        w = np.where(top[None, :] > 0, top[None, :] - w, w)
    return w


def _w_bounds(
    tables: np.ndarray, mu_fmt: FixFormat, ops: Sequence[str], rules: np.ndarray | None, tops: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """``(w_max, w_min)`` ``(K, R)`` of every rule over every code (tables ``(K, n, m, Q)``): the
    chains on the largest and least words, swapped for a probor rule (``V - p``, decreasing in p)."""
    hi = rule_chains(tables.max(axis=3), mu_fmt, ops, rules)
    lo = rule_chains(tables.min(axis=3), mu_fmt, ops, rules)
    top = np.asarray(tops, dtype=object)[None, :]
    comp = np.asarray(tops) > 0
    return np.where(comp[None, :], top - lo, hi), np.where(comp[None, :], top - hi, lo)


def plan_ops(
    tables: np.ndarray,
    mu_fmt: FixFormat,
    ops: Sequence[str],
    rules: np.ndarray | None = None,
    tops: Sequence[int] | None = None,
) -> ProductPlan:
    """The stages of a rule base with OR rules (``docs/datapath.md``, OR rules): every stage
    ``mu_fmt`` with shift ``F_mu`` (``prod`` and ``probor``: ``(p * mu) >> F_mu``, ``probor`` on the
    complement tables and ``w = V - p_n``; ``min``/``max`` no shift), each rule its own op *ops*
    ``[r]``, *tops* ``[r]`` the probor rules' ``V`` (0 others); ``w_max`` exact over the tables
    ``(K, n, m, Q)`` (:func:`_w_bounds`). The loss bound is not used (:func:`d_min_ops` is exact)."""
    n = tables.shape[1]
    w_hi, _ = _w_bounds(tables, mu_fmt, ops, rules, tops or [0] * len(ops))
    w_max = tuple(int(v) for v in w_hi.max(axis=0))
    return ProductPlan((mu_fmt,) * (n - 1), (mu_fmt.frac_bits,) * (n - 1), mu_fmt, w_max, Fraction(0))


def d_min_ops(
    tables: np.ndarray,
    mu_fmt: FixFormat,
    ops: Sequence[str],
    rules: np.ndarray | None = None,
    tops: Sequence[int] | None = None,
) -> int:
    """A lower bound of ``D`` over all codes and cores of ``tables`` ``(K, n, m, Q)`` for the
    stages of :func:`plan_ops`: each rule at least its least ``w`` (:func:`_w_bounds`)."""
    _, w_lo = _w_bounds(tables, mu_fmt, ops, rules, tops or [0] * len(ops))
    return int(min(sum(int(v) for v in row) for row in w_lo))


# ---- sums, output, divider --------------------------------------------------------------------
def sum_formats(w_fmt: FixFormat, c_fmt: FixFormat, n_rules: int) -> tuple[FixFormat, FixFormat]:
    """Exact ``(n_fmt, d_fmt)``: ``W_w + W_c + g`` signed and ``W_w + g`` unsigned, ``g = ceil(log2 R)``."""
    g = (n_rules - 1).bit_length()
    f_n = w_fmt.frac_bits + c_fmt.frac_bits
    n_width = w_fmt.width + c_fmt.width + g
    if n_width > INT64_BITS:
        raise SpecError(f"N needs {n_width} bits (> {INT64_BITS}); reduce prod_bits, c_bits, or the rule count")
    n_fmt = FixFormat(1, n_width - 1 - f_n, f_n)
    d_fmt = FixFormat(0, w_fmt.width + g - w_fmt.frac_bits, w_fmt.frac_bits)
    return n_fmt, d_fmt


def choose_y_format(c_max_int: int, c_fmt: FixFormat, options: SpecOptions) -> tuple[FixFormat, int]:
    """``(y_fmt, div_shift)``: the largest ``F_y`` with ``max|c_int| * 2**(F_y - F_c)`` in ``y_bits``."""
    ybits = options.y_bits
    ymax = (1 << (ybits - 1)) - 1
    b = max(1, int(c_max_int).bit_length())
    safe_frac = c_fmt.frac_bits + (ybits - 1 - b)
    frac = safe_frac if options.y_frac is None else options.y_frac
    s = frac - c_fmt.frac_bits
    bound = (c_max_int << s) if s >= 0 else (c_max_int >> -s)
    if bound > ymax:
        raise SpecError(
            f"option y_frac={frac} lets |y| (<= max|c| = {c_max_int * 2.0**-c_fmt.frac_bits:g}) "
            f"overflow {ybits} bits; the maximum safe y_frac is {safe_frac}"
        )
    return FixFormat(1, ybits - 1 - frac, frac), s


def dividend_bits(n_fmt: FixFormat, div_shift: int) -> int:
    """Width of the divider's dividend ``|N| * 2**div_shift`` (or ``|N| >> -div_shift``)."""
    mag = n_fmt.width - 1 + 1  # |min_int| = 2**(W-1) needs W bits as a magnitude
    return max(1, mag + div_shift)


def d_min_bound(
    tables: np.ndarray, plan: ProductPlan, mu_fmt: FixFormat, rules: np.ndarray | None = None, and_method: str = "prod"
) -> int:
    """A lower bound of ``D`` (w LSBs) over all codes and cores of ``tables`` ``(K, n, m, Q)``.

    Before truncation the grid's ``D`` is separable: ``D_exact(q) = prod_i S_i(q_i) /
    2**sum(shifts)`` with ``S_i(q) = sum_j T_ij[q]``; its minimum is the product of the
    per-input minima. A rule list *rules* ``(R, n)`` (tables per rule) is not separable: each
    rule is at least the product of its tables' minima. Each rule loses less than
    ``plan.loss_bound`` LSBs to the floors, so ``D >= ceil(min D_exact - R * loss_bound)``
    (clamped at 0).
    """
    K, n, m, _ = tables.shape
    total_shift = sum(plan.prod_shifts)
    best: Fraction | None = None
    n_rules = m**n if rules is None else len(rules)
    for c in range(K):
        if and_method == "min":  # each rule is at least the least of its tables' minima
            low = tables[c].min(axis=2)
            idx = rule_mf_indices(n, m) if rules is None else np.asarray(rules)
            prod = sum(min(int(low[i, t]) for i, t in enumerate(row)) for row in idx)
        elif rules is None:
            prod = 1
            for i in range(n):
                prod *= int(tables[c, i].sum(axis=0).min())
        else:
            low = tables[c].min(axis=2)  # (n, m)
            prod = sum(math.prod(int(low[i, t]) for i, t in enumerate(row)) for row in np.asarray(rules))
        v = Fraction(prod, 1 << total_shift) - n_rules * plan.loss_bound
        best = v if best is None or v < best else best
    assert best is not None
    return max(0, math.ceil(best))


def max_abs(values: Sequence[np.ndarray]) -> float:
    """Largest absolute value over a sequence of arrays (0.0 if all are empty)."""
    return max((float(np.max(np.abs(v))) for v in values if np.size(v)), default=0.0)
