"""Fidelity of the fixed-point accelerator against the float model, over every input code.

:func:`sweep` evaluates the bit-accurate reference (same arithmetic as
:mod:`dsgen.reference`) and the float ANFIS on all ``2**(n * Wx)`` codes (the float model at
``x_q = q / (2**Wx - 1)``) and reports the largest output error and the class agreement.

It uses the grid structure for speed: the codes of the last two inputs form one vectorized
block (``2**(2 Wx)`` codes); the product of the earlier inputs' MF words is a per-rule scalar
for each prefix of codes; the float model of a block is a separable tensor contraction.
Every integer stage is the reference's (``p_k = (p_{k-1} mu_k) >> s_k``, exact sums, and
:func:`dsgen.reference.divider_fast`, which equals the restoring divider).
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from dsgen.anfis.params import AnfisParams
from dsgen.errors import SpecError
from dsgen.progress import ProgressFn, silent
from dsgen.reference import divider_fast
from dsgen.spec.design import DesignSpec
from dsgen.spec.range_analysis import code_values, mu_tables

#: Largest exhaustive sweep, in input bits (2**24 codes).
MAX_SWEEP_BITS: int = 24
#: Default fidelity targets (the project's acceptance criteria).
TARGET_MAX_ABS_ERROR: float = 1e-3
TARGET_CLASS_AGREEMENT: float = 0.999


@dataclass(frozen=True)
class FidelityReport:
    """Result of :func:`sweep`.

    Attributes:
        n_codes: number of input code vectors evaluated (``2**(n * Wx)``).
        max_abs_error_vs_float: ``max |y_fixed - y_float|`` over all codes and cores (real units).
        worst_code: the code vector of that maximum; ``worst_core``: its core (0-based).
        per_core_max_abs_error: the maximum per core.
        mean_abs_error_vs_float: mean over all codes and cores.
        class_agreement_vs_float: fraction of codes whose fixed class equals the float class.
        class_mismatches: number of codes where they differ.
        dz_count: number of (code, core) pairs with ``D = 0`` (y forced to 0).
    """

    n_codes: int
    max_abs_error_vs_float: float
    worst_code: tuple[int, ...]
    worst_core: int
    per_core_max_abs_error: tuple[float, ...]
    mean_abs_error_vs_float: float
    class_agreement_vs_float: float
    class_mismatches: int
    dz_count: int

    def meets(self, max_abs_error: float = TARGET_MAX_ABS_ERROR,
              class_agreement: float = TARGET_CLASS_AGREEMENT) -> bool:
        """True when both targets hold."""
        return self.max_abs_error_vs_float <= max_abs_error and self.class_agreement_vs_float >= class_agreement

    def to_dict(self) -> dict:
        d = asdict(self)
        d["worst_code"] = list(self.worst_code)
        d["per_core_max_abs_error"] = list(self.per_core_max_abs_error)
        return d

    def summary(self) -> str:
        return (f"{self.n_codes} codes: max |y_fixed - y_float| = {self.max_abs_error_vs_float:.3g} "
                f"(core {self.worst_core}, codes {list(self.worst_code)}), mean {self.mean_abs_error_vs_float:.3g}; "
                f"class agreement {100 * self.class_agreement_vs_float:.4f} % "
                f"({self.class_mismatches} mismatches); D = 0 in {self.dz_count} (code, core) pairs")


def _check_cores(spec: DesignSpec, cores: Sequence[AnfisParams]) -> None:
    if len(cores) != spec.n_cores:
        raise SpecError(f"the spec has {spec.n_cores} cores, {len(cores)} ANFIS given")
    for k, p in enumerate(cores):
        if (p.n_inputs, p.n_mfs) != (spec.n_inputs, spec.n_mfs):
            raise SpecError(f"core {k}: {p.n_inputs} x {p.n_mfs} MFs, the spec has {spec.n_inputs} x {spec.n_mfs}")
        if not np.array_equal(mu_tables(p, spec.input_bits, spec.mu_fmt, spec.mu_normalize,
                                             spec.mu_fit_candidates), spec.mf_rom_array()[k]):
            raise SpecError(f"core {k}: its MF tables differ from the spec's (not the model of this spec)")


_CHUNK_ROWS = 32  # rows of the second-to-last input per vectorized piece (fits in cache)


def _sums(c_int: np.ndarray, w: np.ndarray, exact_float: bool) -> tuple[np.ndarray, np.ndarray]:
    """``N = c . w`` and ``D = 1 . w`` over the rule axis 0 of *w* ``(R, X)``, exact int64.

    In float mode *c_int* is the ``(2, R)`` float matrix ``[c; 1]`` (see :func:`_sum_matrix`).
    """
    if exact_float:
        nd = c_int @ w
        return nd[0].astype(np.int64), nd[1].astype(np.int64)
    return c_int @ w, w.sum(axis=0)


def _sum_matrix(c_int: np.ndarray, exact_float: bool) -> np.ndarray:
    return np.stack([c_int.astype(np.float64), np.ones(len(c_int))]) if exact_float else c_int


def _last_stage_sums(P: np.ndarray, T_last: np.ndarray, shift: int, c_int: np.ndarray,
                     exact_float: bool) -> tuple[np.ndarray, np.ndarray]:
    """N and D for every (row code, last code): ``w[(a, l)] = (P[a] * T_last[l]) >> shift``.

    ``P`` is ``(A, Q)`` (rule prefix a, code of input n-2), ``T_last`` is ``(m, Q)``. Returns
    ``(Q * Q,)`` arrays ordered (code n-2, code n-1). In float64 mode the floor of the exact
    product scaled by ``2**-shift`` is the shifted integer (all values < 2**53).
    """
    A, Q = P.shape
    m = T_last.shape[0]
    n_out = np.empty(Q * Q, dtype=np.int64)
    d_out = np.empty(Q * Q, dtype=np.int64)
    if exact_float:
        Pf = P.astype(np.float64) * 2.0**-shift
        Tf = T_last.astype(np.float64)
        step = min(_CHUNK_ROWS, Q)
        buf = np.empty((A, m, step, Q))
        for r0 in range(0, Q, step):
            r1 = min(Q, r0 + step)
            b = buf[:, :, : r1 - r0]
            np.multiply(Pf[:, None, r0:r1, None], Tf[None, :, None, :], out=b)
            np.floor(b, out=b)
            n_sum, d_sum = _sums(c_int, b.reshape(A * m, -1), True)
            n_out[r0 * Q:r1 * Q] = n_sum
            d_out[r0 * Q:r1 * Q] = d_sum
        return n_out, d_out
    w = ((P[:, None, :, None] * T_last[None, :, None, :]) >> shift).reshape(A * m, Q * Q)
    return _sums(c_int, w, False)


def _argmax_rows(y: np.ndarray) -> np.ndarray:
    """``argmax(y, axis=0)`` for a short first axis (ties to the lowest index), without strides."""
    best = y[0].copy()
    idx = np.zeros(y.shape[1], dtype=np.int64)
    for k in range(1, y.shape[0]):
        gt = y[k] > best
        idx[gt] = k
        np.maximum(best, y[k], out=best)
    return idx


def sweep(spec: DesignSpec, cores: Sequence[AnfisParams], *, progress: ProgressFn = silent) -> FidelityReport:
    """Exhaustive fixed-vs-float comparison over all ``2**(n * Wx)`` codes (``n * Wx <= 24``)."""
    n, m, K, W = spec.n_inputs, spec.n_mfs, spec.n_cores, spec.input_bits
    if n * W > MAX_SWEEP_BITS:
        raise SpecError(f"an exhaustive sweep of 2**{n * W} codes is too large (at most 2**{MAX_SWEEP_BITS}); "
                        f"use fewer inputs or input_bits")
    _check_cores(spec, cores)
    Q = 1 << W
    T = spec.mf_rom_array()  # (K, n, m, Q)
    C = spec.c_rom_array()  # (K, R)
    x = code_values(W)
    with np.errstate(over="ignore"):
        Mf = np.stack([p.membership(np.repeat(x[:, None], n, axis=1)).transpose(1, 2, 0) for p in cores])
    cf = [np.asarray(p.c, dtype=np.float64) for p in cores]
    shifts = spec.prod_shifts
    inner = min(n, 2)
    n_prefix = n - inner
    scale_y = 2.0**-spec.y_fmt.frac_bits
    # float64 is exact for the last product (< 2**53 before the shift) and for N and D
    last_a = spec.prod_fmts[-2].width if n > 2 else spec.mu_fmt.width  # operand P of the last stage
    exact_float = spec.n_fmt.width <= 53 and (n == 1 or last_a + spec.mu_fmt.width <= 53)

    max_err = np.zeros(K)
    worst: list[tuple[int, ...]] = [()] * K
    sum_err = 0.0
    mismatches = 0
    dz_count = 0
    prefixes = list(itertools.product(range(Q), repeat=n_prefix))
    for pi, prefix in enumerate(prefixes):
        y_fix = np.empty((K, Q**inner))
        y_flt = np.empty((K, Q**inner))
        for c in range(K):
            # integer path: prefix products (scalars per prefix rule), then two vectorized stages
            p = np.ones(1, dtype=np.int64)
            pf = np.ones(1)
            for i, q in enumerate(prefix):
                p = (p[:, None] * T[c, i, :, q][None, :]).reshape(-1)
                pf = (pf[:, None] * Mf[c, i, :, q][None, :]).reshape(-1)
                if i > 0:
                    p = p >> shifts[i - 1]
            if inner == 1:
                n_sum, d_sum = _sums(_sum_matrix(C[c], exact_float), T[c, 0].astype(np.float64) if exact_float else T[c, 0], exact_float)
                Nf = cf[c] @ Mf[c, 0]
                Df = Mf[c, 0].sum(axis=0)
            else:
                i2, i3 = n - 2, n - 1
                if n_prefix == 0:
                    P = T[c, i2]  # (m, Q)
                else:
                    P = ((p[:, None, None] * T[c, i2][None]) >> shifts[i2 - 1]).reshape(-1, Q)
                n_sum, d_sum = _last_stage_sums(P, T[c, i3], shifts[i3 - 1], _sum_matrix(C[c], exact_float), exact_float)
                G = np.tensordot(pf, cf[c].reshape(-1, m, m), axes=(0, 0))  # (m, m)
                Nf = (Mf[c, i2].T @ G @ Mf[c, i3]).reshape(-1)
                Df = (pf.sum() * np.outer(Mf[c, i2].sum(axis=0), Mf[c, i3].sum(axis=0))).reshape(-1)
            y, dz = divider_fast(spec, n_sum, d_sum)
            dz_count += int(dz.sum())
            y_fix[c] = y * scale_y
            with np.errstate(invalid="ignore", divide="ignore"):
                np.divide(Nf, Df, out=y_flt[c])
            if not np.all(Df > 0):  # float D underflowed to 0: y = 0, as in the hardware
                y_flt[c][~(Df > 0)] = 0.0
            err = np.abs(y_fix[c] - y_flt[c])
            j = int(np.argmax(err))
            if err[j] > max_err[c] or not worst[c]:
                max_err[c] = err[j]
                tail = np.unravel_index(j, (Q,) * inner)
                worst[c] = tuple(int(v) for v in prefix) + tuple(int(v) for v in tail)
            sum_err += float(err.sum())
        cls_fix = _argmax_rows(y_fix)
        cls_flt = _argmax_rows(y_flt)
        mismatches += int(np.count_nonzero(cls_fix != cls_flt))
        if n_prefix and pi % 32 == 31:
            progress(f"fidelity sweep: {pi + 1}/{len(prefixes)} blocks")
    n_codes = Q**n
    kw = int(np.argmax(max_err))
    return FidelityReport(
        n_codes=n_codes,
        max_abs_error_vs_float=float(max_err[kw]),
        worst_code=worst[kw],
        worst_core=kw,
        per_core_max_abs_error=tuple(float(v) for v in max_err),
        mean_abs_error_vs_float=sum_err / (n_codes * K),
        class_agreement_vs_float=1.0 - mismatches / n_codes,
        class_mismatches=mismatches,
        dz_count=dz_count,
    )


def sample_sweep(spec: DesignSpec, cores: Sequence[AnfisParams], n_codes: int = 1 << 20, *, seed: int = 0,
                 chunk: int = 1 << 16, progress: ProgressFn = silent) -> FidelityReport:
    """:func:`sweep` on *n_codes* uniformly random code vectors (for ``n * Wx > 24``).

    The corner codes (every input 0 or ``2**Wx - 1``) are always included; the rest is drawn
    with ``numpy.random.default_rng(seed)``, so the report is reproducible. Uses
    :func:`dsgen.reference.accelerator` directly.
    """
    from dsgen.reference import accelerator, y_to_float  # local: the sweep above needs only the divider

    _check_cores(spec, cores)
    n, K = spec.n_inputs, spec.n_cores
    if n_codes < 1:
        raise SpecError(f"n_codes must be >= 1, got {n_codes}")
    corners = np.array(list(itertools.product((0, spec.code_max), repeat=n)), dtype=np.int64)
    rng = np.random.default_rng(seed)
    codes_all = np.concatenate([corners, rng.integers(0, spec.code_max + 1, (max(0, n_codes - len(corners)), n))])
    max_err = np.zeros(K)
    worst: list[tuple[int, ...]] = [tuple(int(v) for v in codes_all[0])] * K
    sum_err, mismatches, dz_count = 0.0, 0, 0
    for start in range(0, len(codes_all), chunk):
        codes = codes_all[start:start + chunk]
        tr = accelerator(spec, codes, check=False)
        xq = codes / float(spec.code_max)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            y_flt = np.stack([p.evaluate(xq) for p in cores], axis=1)
        y_flt = np.where(np.isfinite(y_flt), y_flt, 0.0)
        err = np.abs(y_to_float(spec, tr.y) - y_flt)
        for k in range(K):
            j = int(np.argmax(err[:, k]))
            if err[j, k] > max_err[k]:
                max_err[k] = err[j, k]
                worst[k] = tuple(int(v) for v in codes[j])
        sum_err += float(err.sum())
        mismatches += int(np.count_nonzero(tr.cls != _argmax_rows(y_flt.T) + 1))
        dz_count += int(tr.dz.sum())
        progress(f"fidelity sample: {min(start + chunk, len(codes_all))}/{len(codes_all)} codes")
    total = len(codes_all)
    kw = int(np.argmax(max_err))
    return FidelityReport(n_codes=total, max_abs_error_vs_float=float(max_err[kw]), worst_code=worst[kw],
                          worst_core=kw, per_core_max_abs_error=tuple(float(v) for v in max_err),
                          mean_abs_error_vs_float=sum_err / (total * K),
                          class_agreement_vs_float=1.0 - mismatches / total, class_mismatches=mismatches,
                          dz_count=dz_count)


def fidelity(spec: DesignSpec, cores: Sequence[AnfisParams], *, n_samples: int = 1 << 20, seed: int = 0,
             progress: ProgressFn = silent) -> FidelityReport:
    """:func:`sweep` when ``n * Wx <= 24`` (every code), else :func:`sample_sweep` (*n_samples* codes)."""
    if spec.n_inputs * spec.input_bits <= MAX_SWEEP_BITS:
        return sweep(spec, cores, progress=progress)
    return sample_sweep(spec, cores, n_samples, seed=seed, progress=progress)


def trained_like_cores(*, n_inputs: int = 3, n_mfs: int = 3, n_cores: int = 3, seed: int = 0,
                       n_points: int = 600, ridge: float = 1e-6) -> tuple[AnfisParams, ...]:
    """A reproducible stand-in for a trained model (for tests and benchmarks without a model file).

    ``n_cores`` Gaussian blobs in ``[0, 1]**n``; MFs on the genfis1 grid (centres
    ``linspace(0, 1, m)``, ``a = 1 / (2 (m - 1))``, ``b = 2``), slightly perturbed as training
    would; consequents of core k fitted by least squares to the one-vs-rest target
    ``label == k + 1`` (they can lie far outside [0, 1]).
    """
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0.15, 0.85, (n_cores, n_inputs))
    labels = rng.integers(0, n_cores, n_points)
    x = np.clip(centres[labels] + rng.normal(0.0, 0.08, (n_points, n_inputs)), 0.0, 1.0)
    cores = []
    for k in range(n_cores):
        e = np.tile(np.linspace(0.0, 1.0, n_mfs), (n_inputs, 1)) + rng.normal(0.0, 0.03, (n_inputs, n_mfs))
        a = np.full((n_inputs, n_mfs), 1.0 / (2 * (n_mfs - 1))) * rng.uniform(0.8, 1.2, (n_inputs, n_mfs))
        b = 2.0 * rng.uniform(0.8, 1.3, (n_inputs, n_mfs))
        probe = AnfisParams(a=a, b=b, e=e, c=np.zeros(n_mfs**n_inputs))
        w = probe.rule_weights(x)
        phi = w / w.sum(axis=1, keepdims=True)
        target = (labels == k).astype(np.float64)
        c = np.linalg.solve(phi.T @ phi + ridge * n_points * np.eye(phi.shape[1]), phi.T @ target)
        cores.append(AnfisParams(a=a, b=b, e=e, c=c))
    return tuple(cores)
