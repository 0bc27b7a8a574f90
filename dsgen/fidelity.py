"""Fidelity of the fixed-point accelerator against the float model, over every input code.

:func:`sweep` evaluates the bit-accurate reference (same arithmetic as
:mod:`dsgen.reference`) and the float ANFIS on all ``2**(n * Wx)`` codes (the float model at
``x_q = q / (2**Wx - 1)``) and reports the largest output error and the class agreement.

It uses the grid structure for speed: the codes of the last two inputs form one vectorized
block (``2**(2 Wx)`` codes), whose integer datapath is :class:`dsgen.reference.GridEvaluator`
(the reference's stages, the products of the earlier inputs computed once per block); the
float model of a block is a separable tensor contraction of the same layout.

For a model whose networks name their output range (an imported FIS,
:attr:`dsgen.model_file.TrainedModel.output_ranges`), the figure that counts is the error
relative to that range (:data:`TARGET_REL_ERROR` of it); :func:`width_advice` names the
width whose quantization stands in the way when it is missed. A one-network model is a
regressor: its class agreement is trivially 100 % and no target.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, replace
from typing import Sequence

import numpy as np

from dsgen.anfis.params import AnfisParams
from dsgen.errors import SpecError
from dsgen.progress import ProgressFn, silent
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.range_analysis import code_values, factor_tables, mu_tables
from dsgen.reference import (
    MAX_SWEEP_BITS,
    GridEvaluator,
    accelerator,
    argmax_cores,
    check_sweep_fits,
    sweep_fits,
    y_to_float,
)

__all__ = [
    "MAX_SWEEP_BITS",
    "TARGET_MAX_ABS_ERROR",
    "TARGET_CLASS_AGREEMENT",
    "TARGET_REL_ERROR",
    "FidelityReport",
    "width_advice",
    "sweep",
    "sample_sweep",
    "fidelity",
    "trained_like_cores",
]

#: Default fidelity targets (the project's acceptance criteria).
TARGET_MAX_ABS_ERROR: float = 1e-3
TARGET_CLASS_AGREEMENT: float = 0.999
#: Largest ``max |y_fixed - y_float|`` relative to the output range, for models that name it.
TARGET_REL_ERROR: float = 1e-3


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
        output_spans: the width ``hi - lo`` of each core's output range, where the model names
            them (``None`` otherwise): the relative figures divide by them.
        regressor: the K >= 2 outputs are a regressor's (the spec's ``regressor``): no class
            target (the class figures are still those of the hardware's argmax); left out of
            :meth:`to_dict` when ``False``.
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
    output_spans: tuple[float, ...] | None = None
    regressor: bool = False

    @property
    def n_cores(self) -> int:
        return len(self.per_core_max_abs_error)

    @property
    def is_classifier(self) -> bool:
        """Two or more cores that are not a regressor's outputs: the class agreement is a target."""
        return self.n_cores >= 2 and not self.regressor

    @property
    def per_core_rel_error(self) -> tuple[float, ...] | None:
        """Each core's largest error over its output span (``None`` without :attr:`output_spans`)."""
        if self.output_spans is None:
            return None
        return tuple(e / s for e, s in zip(self.per_core_max_abs_error, self.output_spans))

    @property
    def max_rel_error(self) -> float | None:
        """The largest of :attr:`per_core_rel_error` (``None`` without output spans)."""
        rel = self.per_core_rel_error
        return None if rel is None else max(rel)

    def meets(
        self,
        max_abs_error: float = TARGET_MAX_ABS_ERROR,
        class_agreement: float = TARGET_CLASS_AGREEMENT,
        max_rel_error: float = TARGET_REL_ERROR,
    ) -> bool:
        """True when the targets hold: the error relative to the output range where the model
        names it, else the absolute error; the class agreement only for two or more cores."""
        rel = self.max_rel_error
        error_ok = self.max_abs_error_vs_float <= max_abs_error if rel is None else rel <= max_rel_error
        return error_ok and (not self.is_classifier or self.class_agreement_vs_float >= class_agreement)

    def targets_text(
        self,
        max_abs_error: float = TARGET_MAX_ABS_ERROR,
        class_agreement: float = TARGET_CLASS_AGREEMENT,
        max_rel_error: float = TARGET_REL_ERROR,
    ) -> str:
        """The targets :meth:`meets` applies, in words."""
        err = (
            f"max error <= {max_abs_error:g}"
            if self.output_spans is None
            else f"max error <= {max_rel_error:g} of the output range"
        )
        cls = (
            f"class agreement >= {100 * class_agreement:g} %"
            if self.is_classifier
            else f"no class target ({'one network' if self.n_cores < 2 else 'several outputs'}: a regressor)"
        )
        return f"{err}, {cls}"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["worst_code"] = list(self.worst_code)
        d["per_core_max_abs_error"] = list(self.per_core_max_abs_error)
        if not self.regressor:
            del d["regressor"]
        if self.output_spans is None:
            del d["output_spans"]
        else:
            d["output_spans"] = list(self.output_spans)
            d["per_core_rel_error"] = list(self.per_core_rel_error or ())
            d["max_rel_error"] = self.max_rel_error
        return d

    def summary(self) -> str:
        rel = self.per_core_rel_error
        rel_text = (
            ""
            if rel is None
            else f", {max(rel):.3g} of the output range (core {int(np.argmax(rel))}: {', '.join(f'{v:.3g}' for v in rel)})"
        )
        cls_text = (
            f"class agreement {100 * self.class_agreement_vs_float:.4f} % ({self.class_mismatches} mismatches)"
            if self.is_classifier
            else ("one network: no class" if self.n_cores < 2 else "a regressor's outputs: no class")
        )
        return (
            f"{self.n_codes} codes: max |y_fixed - y_float| = {self.max_abs_error_vs_float:.3g} "
            f"(core {self.worst_core}, codes {list(self.worst_code)}){rel_text}, mean {self.mean_abs_error_vs_float:.3g}; "
            f"{cls_text}; D = 0 in {self.dz_count} (code, core) pairs"
        )

    def with_output_ranges(self, ranges: Sequence[tuple[float, float]] | None) -> "FidelityReport":
        """This report with the output spans of *ranges* (one ``(lo, hi)`` per core, or ``None``)."""
        if ranges is None:
            return replace(self, output_spans=None)
        if len(ranges) != self.n_cores:
            raise SpecError(f"{len(ranges)} output ranges for {self.n_cores} cores")
        return replace(self, output_spans=tuple(float(hi - lo) for lo, hi in ranges))


def _check_cores(spec: DesignSpec, cores: Sequence[AnfisParams]) -> None:
    if len(cores) != spec.n_cores:
        raise SpecError(f"the spec has {spec.n_cores} cores, {len(cores)} ANFIS given")
    for k, p in enumerate(cores):
        if not spec.is_grid:  # a rule list (docs/rules.md): its factor tables
            tables = factor_tables(
                p,
                spec.tables,
                spec.input_bits,
                spec.mu_fmt,
                spec.mu_normalize,
                spec.mu_fit_candidates,
                spec.table_weights,
            )
            if p.n_inputs != spec.n_inputs or [t.tolist() for t in tables] != [
                list(map(list, u)) for u in spec.mf_rom[k]
            ]:
                raise SpecError(f"core {k}: its factor tables differ from the spec's (not the model of this spec)")
            continue
        if (p.n_inputs, p.n_mfs) != (spec.n_inputs, spec.n_mfs):
            raise SpecError(f"core {k}: {p.n_inputs} x {p.n_mfs} MFs, the spec has {spec.n_inputs} x {spec.n_mfs}")
        if not np.array_equal(
            mu_tables(p, spec.input_bits, spec.mu_fmt, spec.mu_normalize, spec.mu_fit_candidates),
            spec.mf_rom_array()[k],
        ):
            raise SpecError(f"core {k}: its MF tables differ from the spec's (not the model of this spec)")


def _dz_values(spec: DesignSpec) -> np.ndarray:
    """Per core, the real output where no rule fires: ``spec.y_dz`` (0 without it)."""
    return y_to_float(spec, np.asarray(spec.y_dz)) if spec.y_dz else np.zeros(spec.n_cores)


def _float_block(Mf: np.ndarray, cf: np.ndarray, prefix: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The float model's ``N`` and ``D`` of one core on the grid block of *prefix* (the layout
    of :class:`~dsgen.reference.GridEvaluator`): ``Mf`` ``(n, m, Q)`` float memberships at the
    code values, ``cf`` ``(R,)`` the consequents."""
    n, m = Mf.shape[0], Mf.shape[1]
    pf = np.ones(1)
    for i, q in enumerate(prefix):
        pf = (pf[:, None] * Mf[i, :, q][None, :]).reshape(-1)
    if n == 1:
        return cf @ Mf[0], Mf[0].sum(axis=0)
    a, b = Mf[n - 2], Mf[n - 1]
    G = np.tensordot(pf, cf.reshape(-1, m, m), axes=(0, 0))  # (m, m)
    Nf = (a.T @ G @ b).reshape(-1)
    Df = (pf.sum() * np.outer(a.sum(axis=0), b.sum(axis=0))).reshape(-1)
    return Nf, Df


def sweep(spec: DesignSpec, cores: Sequence[AnfisParams], *, progress: ProgressFn = silent) -> FidelityReport:
    """Exhaustive fixed-vs-float comparison over all ``2**(n * Wx)`` codes (``n * Wx <= 24``)."""
    check_sweep_fits(spec)
    _check_cores(spec, cores)
    n, K, W = spec.n_inputs, spec.n_cores, spec.input_bits
    grid = GridEvaluator(spec)
    Q, inner, n_blocks = grid.n_codes, grid.inner, grid.n_codes**grid.n_prefix
    x = code_values(W)
    with np.errstate(over="ignore"):
        Mf = np.stack([p.membership(np.repeat(x[:, None], n, axis=1)).transpose(1, 2, 0) for p in cores])
    cf = [np.asarray(p.c, dtype=np.float64) for p in cores]
    scale_y = 2.0**-spec.y_fmt.frac_bits
    y_dz = _dz_values(spec)

    max_err = np.zeros(K)
    worst: list[tuple[int, ...]] = [()] * K
    sum_err = 0.0
    mismatches = 0
    dz_count = 0
    y_flt = np.empty((K, grid.block_size))
    separable = spec.is_grid and not spec.is_linear  # first-order f_r depends on every code
    for pi, prefix in enumerate(grid.prefixes()):
        blk = grid.block(prefix)
        dz_count += int(np.count_nonzero(blk.dz))
        y_fix = blk.y * scale_y
        if not separable:  # a rule list: the float rule weights at the block's code values
            xb = x[grid.codes(prefix)]
        for c in range(K):
            if separable:
                Nf, Df = _float_block(Mf[c], cf[c], prefix)
            else:
                wf = cores[c].rule_weights(xb)
                lin = cores[c].p
                Nf = wf @ cf[c] if lin is None else np.einsum("br,br->b", wf, cf[c][None, :] + xb @ lin.T)
                Df = wf.sum(axis=1)
            if spec.defuzz == "wtsum":  # y = N
                y_flt[c] = Nf
            else:
                with np.errstate(invalid="ignore", divide="ignore"):
                    np.divide(Nf, Df, out=y_flt[c])
            if not np.all(Df > 0):  # no rule fires (or float D underflowed): as in the hardware
                y_flt[c][~(Df > 0)] = y_dz[c]
            err = np.abs(y_fix[c] - y_flt[c])
            j = int(np.argmax(err))
            if err[j] > max_err[c] or not worst[c]:
                max_err[c] = err[j]
                tail = np.unravel_index(j, (Q,) * inner)
                worst[c] = tuple(int(v) for v in prefix) + tuple(int(v) for v in tail)
            sum_err += float(err.sum())
        mismatches += int(np.count_nonzero(blk.cls != argmax_cores(y_flt)))
        if grid.n_prefix and pi % 32 == 31:
            progress(f"fidelity sweep: {pi + 1}/{n_blocks} blocks")
    return _report(Q**n, max_err, worst, sum_err, mismatches, dz_count, spec.regressor)


def _report(
    n_codes: int,
    max_err: np.ndarray,
    worst: list[tuple[int, ...]],
    sum_err: float,
    mismatches: int,
    dz_count: int,
    regressor: bool = False,
) -> FidelityReport:
    """The :class:`FidelityReport` of a sweep over *n_codes* code vectors (per-core maxima)."""
    kw = int(np.argmax(max_err))
    return FidelityReport(
        n_codes=n_codes,
        max_abs_error_vs_float=float(max_err[kw]),
        worst_code=worst[kw],
        worst_core=kw,
        per_core_max_abs_error=tuple(float(v) for v in max_err),
        mean_abs_error_vs_float=sum_err / (n_codes * len(max_err)),
        class_agreement_vs_float=1.0 - mismatches / n_codes,
        class_mismatches=mismatches,
        dz_count=dz_count,
        regressor=regressor,
    )


def sample_sweep(
    spec: DesignSpec,
    cores: Sequence[AnfisParams],
    n_codes: int = 1 << 20,
    *,
    seed: int = 0,
    chunk: int = 1 << 16,
    progress: ProgressFn = silent,
) -> FidelityReport:
    """:func:`sweep` on *n_codes* uniformly random code vectors (for ``n * Wx > 24``).

    The corner codes (every input 0 or ``2**Wx - 1``) are always included; the rest is drawn
    with ``numpy.random.default_rng(seed)``, so the report is reproducible. Uses
    :func:`dsgen.reference.accelerator` directly.
    """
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
        codes = codes_all[start : start + chunk]
        tr = accelerator(spec, codes, check=False)
        xq = codes / float(spec.code_max)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            y_flt = np.stack([p.evaluate(xq) for p in cores], axis=1)
            if spec.y_dz:  # no rule fires: the hardware's (and MATLAB's) midpoint of the range
                d_flt = np.stack([p.rule_weights(xq).sum(axis=1) for p in cores], axis=1)
                y_flt = np.where(d_flt > 0, y_flt, _dz_values(spec)[None, :])
        y_flt = np.where(np.isfinite(y_flt), y_flt, 0.0)
        err = np.abs(y_to_float(spec, tr.y) - y_flt)
        for k in range(K):
            j = int(np.argmax(err[:, k]))
            if err[j, k] > max_err[k]:
                max_err[k] = err[j, k]
                worst[k] = tuple(int(v) for v in codes[j])
        sum_err += float(err.sum())
        mismatches += int(np.count_nonzero(tr.cls != argmax_cores(y_flt.T)))
        dz_count += int(tr.dz.sum())
        progress(f"fidelity sample: {min(start + chunk, len(codes_all))}/{len(codes_all)} codes")
    return _report(len(codes_all), max_err, worst, sum_err, mismatches, dz_count, spec.regressor)


def fidelity(
    spec: DesignSpec,
    cores: Sequence[AnfisParams],
    *,
    n_samples: int = 1 << 20,
    seed: int = 0,
    progress: ProgressFn = silent,
    output_ranges: Sequence[tuple[float, float]] | None = None,
) -> FidelityReport:
    """:func:`sweep` when ``n * Wx <= 24`` (every code), else :func:`sample_sweep` (*n_samples*
    codes); with *output_ranges* (one per core) the report also gives the relative figures."""
    if sweep_fits(spec):
        report = sweep(spec, cores, progress=progress)
    else:
        report = sample_sweep(spec, cores, n_samples, seed=seed, progress=progress)
    return report.with_output_ranges(output_ranges)


def width_advice(spec: DesignSpec, cores: Sequence[AnfisParams], report: FidelityReport) -> str:
    """Which width to raise when *report* misses its error target, in words.

    The consequents' rounding alone moves ``y`` by up to ``max_r |c_r - c_int_r 2**-F_c|``
    (``y`` is a weighted average of them); where that is at least half the error, ``c_bits``
    is the width to raise, else the membership and product words (``mu_bits``, ``prod_bits``).
    Either may already be at the DSP multiplier port it feeds (``dsp_b_bits``, ``dsp_a_bits``),
    which then has to be raised with it.
    """
    worst = report.worst_core
    scale = 2.0**-spec.c_fmt.frac_bits
    c_dev = np.abs(np.asarray(cores[worst].c) - np.asarray(spec.c_rom[worst], dtype=np.float64) * scale)
    lin = cores[worst].p
    if lin is not None:  # first order: f_r moves by the rounding of q' and of every p' times the code
        p_code = np.asarray(lin) / spec.code_max
        p_dev = np.abs(p_code - spec.lin_rom_array()[worst].astype(np.float64) * scale) * spec.code_max
        c_dev = c_dev + p_dev.sum(axis=1)
    c_err = float(np.max(c_dev))
    if c_err >= 0.5 * report.per_core_max_abs_error[worst] and lin is not None:
        return (
            f"raise c_bits (at most dsp_b_bits; the first-order coefficient words are {spec.c_fmt}, f {spec.f_fmt}): "
            f"rounding the coefficients alone moves y by up to {c_err:.3g}"
        )
    if c_err >= 0.5 * report.per_core_max_abs_error[worst]:
        at_port = ", the DSP B port's width: raise dsp_b_bits with it" if spec.c_fmt.width >= spec.dsp_b_bits else ""
        return (
            f"raise c_bits (now {spec.c_fmt.width}{at_port}): rounding the consequents to {spec.c_fmt} alone moves "
            f"y by up to {c_err:.3g}"
        )
    mu_port = ", the DSP B port's limit: raise dsp_b_bits with it" if spec.mu_fmt.width >= spec.dsp_b_bits - 1 else ""
    return (
        f"raise mu_bits (now {spec.mu_fmt.width}{mu_port}) and prod_bits: the membership and product words, not "
        f"the consequents (rounding them costs {c_err:.3g}), limit the precision"
    )


def trained_like_cores(
    *, n_inputs: int = 3, n_mfs: int = 3, n_cores: int = 3, seed: int = 0, n_points: int = 600, ridge: float = 1e-6
) -> tuple[AnfisParams, ...]:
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
