"""MATLAB's membership functions in ``jax.numpy``: what the general trainer differentiates.

One entry per MATLAB input MF type, beside the NumPy registry :mod:`dsgen.fis.mf` (the float
reference), with the same names and the same parameter order. Each type's elementwise core
takes the inputs and one array per parameter, broadcast: :func:`membership` gives the degrees
``(N, m)`` of the inputs ``x`` ``(N,)`` in the ``m`` MFs of one input ``p`` ``(m, P)`` (MATLAB's
order in the last axis), :func:`membership_t` the same numbers as ``(m, N)``, the layout the
trainer's block passes use. Values equal :mod:`dsgen.fis.mf`
to rounding (the tests check 1e-12), edge cases included: a ``trimf``/``trapmf`` shoulder
(``a == b``), ``smf``/``zmf``/``pimf`` with ``a >= b`` (a step), ``mu = 1`` at a bell's centre.

Gradients come from JAX autodiff (``gbellmf``: a hand-written JVP, MATLAB's analytic derivative
from the forward's logarithm and exponential, fewer transcendental calls than autodiff). Every division and logarithm is guarded so that no branch
MATLAB does not take produces a NaN (a ``where`` picks a value, but autodiff differentiates
both branches): the gradient is finite everywhere and equals MATLAB's analytic derivative
(``fisMfDerivative`` of the toolbox's anfis MEX source) wherever the MF is differentiable. At
the kinks of the piecewise types (a corner of a triangle, the boundary of a spline piece) the
one-sided derivative of the branch MATLAB's formula selects is returned; ``trapmf`` follows the
side whose ramp is the minimum, ``dsigmf`` the sign of ``s1 - s2``, as MATLAB does.

**Domain repair** (:func:`repair`): after a gradient step a parameter vector can leave the set
MATLAB accepts. MATLAB's anfis MEX then stops training with an error ("Illegal parameters in
fisTriangleMf() --> a > b"); dsgen repairs instead, with the smallest change that makes the MF
valid again, and never produces a NaN:

* a width (``gaussmf`` sigma, ``gauss2mf`` sig1/sig2, ``gbellmf`` a) keeps ``|w| >= min_width``
  (its sign kept, 0 becomes ``+min_width``): the MF is a function of ``w**2``, so the sign is
  immaterial, and 0 is the one value MATLAB refuses;
* a ``gbellmf`` exponent b stays in ``[min_slope, max_slope]``;
* ordered points (``trimf`` a <= b <= c; ``trapmf`` a <= b <= c <= d, the order the MEX's
  ``fisTrapezoidMf`` requires) are replaced by their Euclidean projection onto the ordered set
  (isotonic regression: points that crossed meet at their mean, e.g. a shoulder), only when they
  are out of order (a valid vector is never touched);
* the sigmoid and spline types (``sigmf``, ``dsigmf``, ``psigmf``, ``smf``, ``zmf``, ``pimf``)
  accept every finite vector (a spline with ``a >= b`` is MATLAB's step): nothing to repair.

Call these inside :func:`dsgen.anfis.jax_forward.x64` (float64).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero

from dsgen.fis.mf import MF_TYPES

__all__ = ["JaxMf", "JAX_MF_TYPES", "membership", "membership_t", "repair"]

Array = jax.Array


def _safe(d: Array) -> Array:
    """*d* where it is not 0, else 1 (a denominator for a branch that is not taken there)."""
    return jnp.where(d != 0.0, d, 1.0)


def _cols(x: Array, p: Array) -> tuple[Array, ...]:
    """``x`` as a column ``(N, 1)`` and each parameter as a row ``(1, m)``: degrees ``(N, m)``."""
    return (x[:, None],) + tuple(p[None, :, k] for k in range(p.shape[1]))


def _rows(x: Array, p: Array) -> tuple[Array, ...]:
    """``x`` as a row ``(1, N)`` and each parameter as a column ``(m, 1)``: degrees ``(m, N)``."""
    return (x[None, :],) + tuple(p[:, k : k + 1] for k in range(p.shape[1]))


def _gauss(x: Array, sigma: Array, c: Array) -> Array:
    return jnp.exp(-((x - c) ** 2) / (2.0 * sigma**2))


def _sig(x: Array, a: Array, c: Array) -> Array:
    # MATLAB: 1 / (1 + exp(-a (x - c))); the logistic function is the same value without overflow
    return jax.nn.sigmoid(a * (x - c))


#: A finite bound for a bell's ``z^2`` and ``log z^2`` (``0 * inf`` would be NaN).
_BIG = 1e300


def _gbell_parts(x: Array, a: Array, b: Array, c: Array) -> tuple[Array, Array, Array]:
    """``x - c``, ``log z^2`` and ``mu`` of a bell, ``log z^2`` clamped to ``[-BIG, log BIG]``
    (:data:`_BIG`): at the centre ``b log z^2`` is then ``-inf`` or a huge negative number for
    ``b > 0`` (``t = 0``, ``mu = 1``), ``+inf`` for ``b < 0`` (``mu = 0``: ``0^b = inf``) and 0
    for ``b == 0`` (``mu = 1/2``: ``0^0 = 1``), as MATLAB and :mod:`dsgen.fis.mf`, never the NaN
    of ``0 * inf``; a capped ``z^2`` gives ``mu < 1e-150`` for ``b >= 1/2``. No ``where``: a
    select over the exponential measured 1.3x slower per least-squares pass (XLA:CPU)."""
    d = x - c
    log_z2 = jnp.maximum(jnp.log(jnp.minimum((d / a) ** 2, _BIG)), -_BIG)
    return d, log_z2, 1.0 / (1.0 + jnp.exp(b * log_z2))


@jax.custom_jvp
def gbellmf(x: Array, a: Array, b: Array, c: Array) -> Array:
    """``1 / (1 + t)``, ``t = (((x - c) / a)^2)^b = exp(b log z^2)`` (:func:`_gbell_parts`); its
    derivatives (:func:`_gbellmf_jvp`) share the forward's logarithm and exponential."""
    return _gbell_parts(x, a, b, c)[2]


def _is_zero(tangent: Any) -> bool:
    return isinstance(tangent, SymbolicZero)


@gbellmf.defjvp
def _gbellmf_jvp(primals: tuple[Array, ...], tangents: tuple[Any, ...]) -> tuple[Array, Array]:
    """MATLAB's analytic derivative (``fisMfDerivative``) from the forward's intermediates: with
    ``s = mu (1 - mu)`` (``= t / (1 + t)^2``), ``dmu/da = 2 b s / a``, ``dmu/db = -s log z^2``,
    ``dmu/dc = -dmu/dx = 2 b s / (x - c)``; 0 where ``mu`` is 0 or 1 (``s == 0``: at the centre,
    or where ``t`` overflows; the centre's zero ``x - c`` is replaced by 1 there, select-free), and nothing computed for a tangent that is a symbolic zero (``x`` in training)."""
    x, a, b, c = primals
    x_dot, a_dot, b_dot, c_dot = tangents
    d, log_z2, mu = _gbell_parts(x, a, b, c)
    s = mu * (1.0 - mu)
    terms = []
    if not (_is_zero(x_dot) and _is_zero(c_dot)):
        d_dot = (0.0 if _is_zero(x_dot) else x_dot) - (0.0 if _is_zero(c_dot) else c_dot)
        terms.append((-2.0 * b) * s / (d + (d == 0.0).astype(d.dtype)) * d_dot)
    if not _is_zero(a_dot):
        terms.append(s * (2.0 * b / a) * a_dot)
    if not _is_zero(b_dot):
        terms.append(-(s * log_z2) * b_dot)
    out = terms[0] if terms else jnp.zeros_like(mu)
    for term in terms[1:]:
        out = out + term
    return mu, out


gbellmf.defjvp(_gbellmf_jvp, symbolic_zeros=True)


def gaussmf(x: Array, sigma: Array, c: Array) -> Array:
    return _gauss(x, sigma, c)


def gauss2mf(x: Array, s1: Array, c1: Array, s2: Array, c2: Array) -> Array:
    y1 = jnp.where(x <= c1, _gauss(x, s1, c1), 1.0)
    y2 = jnp.where(x >= c2, _gauss(x, s2, c2), 1.0)
    return y1 * y2


def trimf(x: Array, a: Array, b: Array, c: Array) -> Array:
    left = jnp.where((a < x) & (x < b), (x - a) / _safe(b - a), 0.0)  # empty interval when a == b
    y = jnp.where((b < x) & (x < c), (c - x) / _safe(c - b), left)
    return jnp.where(x == b, 1.0, y)


def trapmf(x: Array, a: Array, b: Array, c: Array, d: Array) -> Array:
    y1 = jnp.where(x >= b, 1.0, jnp.where((a <= x) & (x < b), (x - a) / _safe(b - a), 0.0))
    y2 = jnp.where(x <= c, 1.0, jnp.where((c < x) & (x <= d), (d - x) / _safe(d - c), 0.0))
    return jnp.where(y1 <= y2, y1, y2)  # MATLAB's MEX differentiates y1 where y == y1


def sigmf(x: Array, a: Array, c: Array) -> Array:
    return _sig(x, a, c)


def dsigmf(x: Array, a1: Array, c1: Array, a2: Array, c2: Array) -> Array:
    d = _sig(x, a1, c1) - _sig(x, a2, c2)
    return jnp.where(d >= 0.0, d, -d)  # |d| with MATLAB's sign convention (+1 where s1 >= s2)


def psigmf(x: Array, a1: Array, c1: Array, a2: Array, c2: Array) -> Array:
    return _sig(x, a1, c1) * _sig(x, a2, c2)


def _smf(x: Array, a: Array, b: Array) -> Array:
    mid = (a + b) / 2.0
    w = _safe(b - a)
    y = jnp.where((a < x) & (x <= mid), 2.0 * ((x - a) / w) ** 2, 0.0)
    y = jnp.where((mid < x) & (x <= b), 1.0 - 2.0 * ((b - x) / w) ** 2, y)
    y = jnp.where(b <= x, 1.0, y)
    return jnp.where(a >= b, jnp.where(x >= mid, 1.0, 0.0), y)


def _zmf(x: Array, a: Array, b: Array) -> Array:
    mid = (a + b) / 2.0
    w = _safe(a - b)
    y = jnp.where(x <= a, 1.0, 0.0)
    y = jnp.where((a < x) & (x <= mid), 1.0 - 2.0 * ((x - a) / w) ** 2, y)
    y = jnp.where((mid < x) & (x <= b), 2.0 * ((b - x) / w) ** 2, y)
    y = jnp.where(b <= x, 0.0, y)
    return jnp.where(a >= b, jnp.where(x <= mid, 1.0, 0.0), y)


def smf(x: Array, a: Array, b: Array) -> Array:
    return _smf(x, a, b)


def zmf(x: Array, a: Array, b: Array) -> Array:
    return _zmf(x, a, b)


def pimf(x: Array, a: Array, b: Array, c: Array, d: Array) -> Array:
    return _smf(x, a, b) * _zmf(x, c, d)


# ---------------------------------------------------------------------------------------- repair
def _isotonic(p: Array) -> Array:
    """Row-wise Euclidean projection of ``p`` ``(m, L)`` onto ``p[:, 0] <= ... <= p[:, L-1]``
    (isotonic regression, the min-max formula over segment means; L <= 4 here)."""
    n = p.shape[1]
    cums = jnp.concatenate([jnp.zeros((p.shape[0], 1)), jnp.cumsum(p, axis=1)], axis=1)
    out = []
    for i in range(n):
        best = None
        for j in range(i + 1):
            worst = None
            for k in range(i, n):
                mean = (cums[:, k + 1] - cums[:, j]) / float(k - j + 1)
                worst = mean if worst is None else jnp.minimum(worst, mean)
            assert worst is not None
            best = worst if best is None else jnp.maximum(best, worst)
        assert best is not None
        out.append(best)
    projected = jnp.stack(out, axis=1)
    crossed = jnp.any(p[:, 1:] < p[:, :-1], axis=1, keepdims=True)
    return jnp.where(crossed, projected, p)


def _width(w: Array, min_width: Array) -> Array:
    return jnp.where(jnp.abs(w) >= min_width, w, jnp.where(w < 0.0, -min_width, min_width))


@dataclass(frozen=True)
class JaxMf:
    """One MF type for training: its elementwise JAX *core* ``(x, p_1, .., p_P) -> mu`` (MATLAB's
    parameter order, broadcast), the indices of its width parameters, of a bell exponent, and of
    points that must stay ordered."""

    name: str
    core: Callable[..., Array]
    widths: tuple[int, ...] = ()
    exponents: tuple[int, ...] = ()
    ordered: tuple[int, ...] = ()

    @property
    def n_params(self) -> int:
        return MF_TYPES[self.name].n_params

    def function(self, x: Array, p: Array) -> Array:
        """``(N, m)`` degrees of inputs ``x`` ``(N,)`` in the MFs ``p`` ``(m, P)``."""
        return self.core(*_cols(x, p))

    def function_t(self, x: Array, p: Array) -> Array:
        """:meth:`function` transposed, ``(m, N)``: the same numbers, computed along the samples
        (the layout XLA vectorizes: measured 1.3x faster per first-order gbell block pass)."""
        return self.core(*_rows(x, p))

    def repair(self, p: Array, min_width: Array, min_slope: Array, max_slope: Array) -> Array:
        """*p* ``(m, P)`` moved back into the valid domain (module doc); valid rows unchanged."""
        for k in self.widths:
            p = p.at[:, k].set(_width(p[:, k], min_width))
        for k in self.exponents:
            p = p.at[:, k].set(jnp.clip(p[:, k], min_slope, max_slope))
        if self.ordered:
            idx = jnp.asarray(self.ordered)
            p = p.at[:, idx].set(_isotonic(p[:, idx]))
        return p


#: Every MATLAB input MF type, by MATLAB name (the keys and order of :data:`dsgen.fis.mf.MF_TYPES`).
JAX_MF_TYPES: dict[str, JaxMf] = {
    t.name: t
    for t in (
        JaxMf("gbellmf", gbellmf, widths=(0,), exponents=(1,)),
        JaxMf("gaussmf", gaussmf, widths=(0,)),
        JaxMf("gauss2mf", gauss2mf, widths=(0, 2)),
        JaxMf("trimf", trimf, ordered=(0, 1, 2)),
        JaxMf("trapmf", trapmf, ordered=(0, 1, 2, 3)),
        JaxMf("sigmf", sigmf),
        JaxMf("dsigmf", dsigmf),
        JaxMf("psigmf", psigmf),
        JaxMf("smf", smf),
        JaxMf("zmf", zmf),
        JaxMf("pimf", pimf),
    )
}
assert list(JAX_MF_TYPES) == list(MF_TYPES), "one JAX form per MF type of dsgen.fis.mf"


def membership(name: str, x: Array, p: Array) -> Array:
    """``(N, m)`` degrees of the *m* MFs of type *name* with parameters ``p`` ``(m, P)``."""
    return JAX_MF_TYPES[name].function(x, p)


def membership_t(name: str, x: Array, p: Array) -> Array:
    """``(m, N)``: :func:`membership` transposed, computed in that layout."""
    return JAX_MF_TYPES[name].function_t(x, p)


def repair(name: str, p: Array, min_width: Array, min_slope: Array, max_slope: Array) -> Array:
    """:meth:`JaxMf.repair` of the type *name*."""
    return JAX_MF_TYPES[name].repair(p, min_width, min_slope, max_slope)
