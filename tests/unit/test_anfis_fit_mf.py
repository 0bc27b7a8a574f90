"""The JAX MF registry of the general trainer (dsgen.anfis.jax_mf): every MATLAB MF type's
forward pass against the NumPy reference dsgen.fis.mf, its autodiff gradient against central
finite differences, finite gradients at the edge cases, and the domain repair."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dsgen.anfis import jax_mf as jm
from dsgen.anfis.jax_forward import x64
from dsgen.fis.mf import MF_TYPES

#: Per type: parameter rows (m, P) in MATLAB's order, valid and well inside their domain, on
#: an input axis around [0, 10]; plus edge cases MATLAB accepts (shoulders, steps, c1 > c2).
PARAMS: dict[str, list[list[float]]] = {
    "gbellmf": [[2.0, 2.0, 5.0], [1.5, 0.7, 2.0], [-3.0, 3.5, 8.0]],
    "gaussmf": [[1.5, 2.0], [-2.5, 7.0], [0.8, 5.0]],
    "gauss2mf": [[1.0, 3.0, 2.0, 6.0], [1.5, 6.0, 0.7, 4.0], [-0.9, 1.0, 1.2, 9.0]],
    "trimf": [[1.0, 4.0, 8.0], [2.0, 2.0, 6.0], [5.0, 9.0, 9.0]],
    "trapmf": [[1.0, 2.5, 4.0, 6.0], [3.0, 3.0, 5.0, 8.0], [4.0, 6.5, 9.0, 9.0], [2.0, 5.0, 4.0, 7.0]],
    "sigmf": [[2.0, 5.0], [-1.5, 3.0], [0.4, 8.0]],
    "dsigmf": [[5.0, 2.0, 5.0, 7.0], [2.0, 6.0, 1.0, 3.0], [-2.0, 4.0, 3.0, 6.0]],
    "psigmf": [[2.0, 3.0, -5.0, 8.0], [1.0, 1.0, -1.0, 9.0], [4.0, 5.0, 2.0, 2.0]],
    "smf": [[1.0, 8.0], [3.0, 5.0], [6.0, 4.0]],
    "zmf": [[2.0, 9.0], [4.0, 6.0], [7.0, 7.0]],
    "pimf": [[1.0, 4.0, 5.0, 10.0], [2.0, 3.0, 3.5, 6.0], [5.0, 4.0, 8.0, 9.0]],
}


def _x(params: list[list[float]]) -> np.ndarray:
    """A dense grid, every parameter value, the midpoints of pairs and points just beside them."""
    pts = set(np.linspace(-2.0, 12.0, 281).tolist())
    for row in params:
        for p in row:
            pts.update({p, np.nextafter(p, -np.inf), np.nextafter(p, np.inf)})
        for i in range(len(row)):
            for j in range(i + 1, len(row)):
                pts.add((row[i] + row[j]) / 2.0)
    return np.array(sorted(pts))


def test_the_registry_has_every_matlab_type_with_matlab_parameter_counts():
    assert list(jm.JAX_MF_TYPES) == list(MF_TYPES)
    assert set(PARAMS) == set(MF_TYPES)
    for name, t in jm.JAX_MF_TYPES.items():
        assert t.n_params == MF_TYPES[name].n_params
        assert all(len(row) == t.n_params for row in PARAMS[name])


def _smooth_points(p: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random points at least 0.05 from every parameter value and every pair midpoint (the kinks)."""
    kinks = np.array(sorted({v for row in p for v in row} | {(a + b) / 2 for row in p for a in row for b in row}))
    x = rng.uniform(-1.0, 11.0, 400)
    keep = np.min(np.abs(x[:, None] - kinks[None, :]), axis=1) > 0.05
    return x[keep]


@pytest.mark.parametrize("name", list(MF_TYPES))
def test_forward_and_gradient_against_numpy_and_finite_differences(name):
    """One compiled program per type: the degrees on a grid holding every edge case (against
    dsgen.fis.mf), the autodiff gradient there (finite: no NaN from a branch not taken), and the
    gradient at smooth points against central differences of 2 P m perturbed parameter sets."""
    rng = np.random.default_rng(7)
    p = np.array(PARAMS[name])
    x_edge = _x(PARAMS[name])
    x = _smooth_points(p, rng)
    weights = rng.normal(size=(x.size, p.shape[0]))
    h = 1e-6
    steps = np.zeros((p.size,) + p.shape)
    for k, idx in enumerate(np.ndindex(p.shape)):
        steps[(k,) + idx] = h

    def loss(q):
        return jnp.sum(jm.membership(name, jnp.asarray(x), q) * weights)

    @jax.jit
    def run(q, batch):
        mu_edge = jm.membership(name, jnp.asarray(x_edge), q)
        g_edge = jax.grad(lambda r: jnp.sum(jm.membership(name, jnp.asarray(x_edge), r)))(q)
        return mu_edge, g_edge, jax.grad(loss)(q), jax.vmap(loss)(batch)

    with x64():
        mu, g_edge, grad, losses = (np.asarray(v) for v in run(jnp.asarray(p), np.concatenate([p + steps, p - steps])))
    ref = np.stack([MF_TYPES[name].function(x_edge, row) for row in p], axis=1)
    assert mu.shape == (x_edge.size, p.shape[0])
    np.testing.assert_allclose(mu, ref, rtol=0, atol=1e-12)
    # not vacuous: each MF rises and falls on the grid (a gauss2mf with c1 > c2 peaks below 1)
    assert np.all(ref.max(axis=0) > 0.4) and np.all(ref.min(axis=0) < 0.4)
    assert np.all(np.isfinite(g_edge))
    fd = ((losses[: p.size] - losses[p.size :]) / (2 * h)).reshape(p.shape)
    assert np.all(np.isfinite(grad))
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(fd).max()))
    assert np.abs(grad).max() > 1e-3  # the loss does depend on the parameters


def test_gbell_gradient_is_matlabs_analytic_derivative():
    """MATLAB's fisMfDerivative for gbellmf: d/da = 2 b t / (a (1 + t)^2), d/db = -log(z^2) t / (1 + t)^2,
    d/dc = 2 b t / ((x - c)(1 + t)^2), t = (z^2)^b, z = (x - c) / a (0 at the centre)."""
    a, b, c = 1.7, 2.3, 4.0
    x = np.array([0.5, 3.0, 3.99, 4.5, 7.0])
    z2 = ((x - c) / a) ** 2
    t = z2**b
    den = (1 + t) ** 2
    want = np.stack([2 * b * t / (a * den), -np.log(z2) * t / den, 2 * b * t / ((x - c) * den)], axis=1)
    with x64():
        jac = np.asarray(
            jax.jit(jax.jacobian(lambda q: jm.membership("gbellmf", jnp.asarray(x), q)[:, 0]))(jnp.array([[a, b, c]]))
        )
    # absolute 1e-13: near the centre autodiff's mu (1 - mu) cancels where MATLAB's t / (1 + t)^2 does not
    np.testing.assert_allclose(jac[:, 0, :], want, rtol=1e-9, atol=1e-13)


def test_gbell_centre_and_far_tail_for_every_exponent_sign():
    """The select-free bell: at the centre 1 (b > 0), 1/2 (b == 0, 0^0 = 1), 0 (b < 0), as
    dsgen.fis.mf and MATLAB; at an overflowing z^2 0 (b > 0); derivatives finite everywhere."""
    x = np.array([4.0, 4.0 + 1e-200, 5.0, 1e200])

    @jax.jit
    def run(row):
        mu = jm.membership("gbellmf", jnp.asarray(x), row)
        jac = jax.jacobian(lambda q: jm.membership("gbellmf", jnp.asarray(x), q)[:, 0])(row)
        return mu[:, 0], jm.membership_t("gbellmf", jnp.asarray(x), row)[0], jac

    for b in (2.3, 0.0, -1.5):
        row = np.array([[1.7, b, 4.0]])
        with x64():
            mu, mu_t, jac = (np.asarray(v) for v in run(jnp.asarray(row)))
        np.testing.assert_array_equal(mu, mu_t)
        np.testing.assert_allclose(mu, MF_TYPES["gbellmf"].function(x, row[0]), rtol=0, atol=1e-15)
        assert mu[0] == {2.3: 1.0, 0.0: 0.5, -1.5: 0.0}[b]
        assert np.all(np.isfinite(jac))


def _repair(name: str, rows: list[list[float]], min_width: float = 1e-3) -> np.ndarray:
    with x64():
        return np.asarray(_jit_repair(name, jnp.asarray(np.array(rows)), min_width, 0.01, 100.0))


_jit_repair = jax.jit(jm.repair, static_argnums=0)


def test_repair_projects_crossed_points_back_into_order():
    # trimf: b fell below a -> both at their mean (a shoulder); a valid row unchanged bit for bit
    out = _repair("trimf", [[0.5, 0.3, 0.9], [0.1, 0.2, 0.3], [0.0, 1.0, 0.2]])
    np.testing.assert_allclose(out[0], [0.4, 0.4, 0.9], rtol=1e-15)
    assert out[1].tolist() == [0.1, 0.2, 0.3]
    np.testing.assert_allclose(out[2], [0.0, 0.6, 0.6], rtol=1e-15)  # c crossed b: they pool
    # trapmf: the Euclidean projection onto a <= b <= c <= d (isotonic regression)
    out = _repair("trapmf", [[0.0, 0.5, 0.4, 1.0], [0.9, 0.1, 0.2, 0.3], [0.0, 0.2, 0.4, 0.6]])
    np.testing.assert_allclose(out[0], [0.0, 0.45, 0.45, 1.0], rtol=1e-15)
    np.testing.assert_allclose(out[1], [0.375] * 4, rtol=1e-15)  # all four pool: mean 1.5 / 4
    assert out[2].tolist() == [0.0, 0.2, 0.4, 0.6]
    for row in _repair("trapmf", np.random.default_rng(1).normal(size=(50, 4)).tolist()):
        assert np.all(np.diff(row) >= 0)


def test_repair_keeps_widths_away_from_zero_and_bell_exponents_in_range():
    out = _repair("gaussmf", [[0.0, 1.0], [-1e-9, 2.0], [-0.5, 3.0], [0.2, 4.0]])
    assert out[:, 0].tolist() == [1e-3, -1e-3, -0.5, 0.2] and out[:, 1].tolist() == [1.0, 2.0, 3.0, 4.0]
    out = _repair("gbellmf", [[1e-5, 0.001, 0.5], [0.3, 500.0, 0.5], [0.3, 2.0, 0.5]])
    assert out.tolist() == [[1e-3, 0.01, 0.5], [0.3, 100.0, 0.5], [0.3, 2.0, 0.5]]
    out = _repair("gauss2mf", [[0.0, 1.0, 0.0, 2.0]])
    assert out.tolist() == [[1e-3, 1.0, 1e-3, 2.0]]


@pytest.mark.parametrize("name", ["sigmf", "dsigmf", "psigmf", "smf", "zmf", "pimf"])
def test_types_valid_for_every_finite_vector_are_never_repaired(name):
    rows = np.random.default_rng(3).normal(size=(20, MF_TYPES[name].n_params)).tolist()
    assert _repair(name, rows).tolist() == rows
