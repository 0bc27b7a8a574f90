"""ANFIS forward pass (JAX and NumPy) against hand-computed values; genfis1 layout; gradient."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dsgen.anfis import jax_forward as jf
from dsgen.anfis.init import genfis1
from dsgen.anfis.params import AnfisParams, rule_mf_indices
from dsgen.errors import DsgenError


def _sq_error(a, b, e, c, x, t):  # noqa: ANN001, ANN202 - the error hybrid learning descends
    r = jf.evaluate(a, b, e, c, x) - t
    return jnp.sum(r * r)


_evaluate = jax.jit(jf.evaluate)
_membership = jax.jit(jf.membership)
_firing = jax.jit(jf.firing_strengths)
_norm = jax.jit(jf.normalized_firing)
_grad = jax.jit(jax.grad(_sq_error, argnums=(0, 1, 2)))


def _both(p: AnfisParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with jf.x64():
        y_jax = np.asarray(_evaluate(p.a, p.b, p.e, p.c, x))
    return y_jax, p.evaluate(x)


def test_one_input_two_mfs_by_hand() -> None:
    # mu1 = 1/(1+|x/0.5|^2), mu2 = 1/(1+|(x-1)/0.5|^4); y = (mu1*1 + mu2*3)/(mu1+mu2)
    p = AnfisParams(
        a=np.array([[0.5, 0.5]]), b=np.array([[1.0, 2.0]]), e=np.array([[0.0, 1.0]]), c=np.array([1.0, 3.0])
    )
    x = np.array([[0.5], [0.0], [1.0]])
    expected = np.array([2.0, 10.0 / 9.0, 8.0 / 3.0])  # (0.5,0.5); (1,1/17); (1/5,1)
    for y in _both(p, x):
        np.testing.assert_allclose(y, expected, rtol=1e-15, atol=0)
    with jf.x64():
        mu = np.asarray(_membership(p.a, p.b, p.e, x))
    np.testing.assert_allclose(mu[:, 0, :], [[0.5, 0.5], [1.0, 1 / 17], [0.2, 1.0]], rtol=1e-15)


def test_two_inputs_rule_order_by_hand() -> None:
    # input 1: MFs at 0 and 2 (a=1), input 2: MFs at 0 and 1 (a=0.5), all b=1
    # rules (last input fastest): (0,0) (0,1) (1,0) (1,1) with consequents 0 1 2 3
    p = AnfisParams(
        a=np.array([[1.0, 1.0], [0.5, 0.5]]),
        b=np.ones((2, 2)),
        e=np.array([[0.0, 2.0], [0.0, 1.0]]),
        c=np.array([0.0, 1.0, 2.0, 3.0]),
    )
    x = np.array([[0.0, 0.5], [2.0, 0.0]])
    # x=(0,0.5): mu1=(1,1/5), mu2=(1/2,1/2) -> w=(1/2,1/2,1/10,1/10), y=1/1.2
    # x=(2,0):   mu1=(1/5,1), mu2=(1,1/5)   -> w=(1/5,1/25,1,1/5),   y=(66/25)/(36/25)
    w_expected = np.array([[0.5, 0.5, 0.1, 0.1], [0.2, 0.04, 1.0, 0.2]])
    np.testing.assert_allclose(p.rule_weights(x), w_expected, rtol=1e-15)
    with jf.x64():
        w_jax = np.asarray(_firing(p.a, p.b, p.e, x))
    np.testing.assert_allclose(w_jax, w_expected, rtol=1e-15)
    for y in _both(p, x):
        np.testing.assert_allclose(y, [5.0 / 6.0, 11.0 / 6.0], rtol=1e-15)


@pytest.mark.parametrize("n,m", [(1, 3), (2, 2), (3, 3), (4, 2), (2, 5)])
def test_jax_matches_numpy_reference(n: int, m: int) -> None:
    rng = np.random.default_rng(n * 10 + m)
    p = AnfisParams(
        a=rng.uniform(0.1, 0.6, (n, m)) * rng.choice([-1, 1], (n, m)),
        b=rng.uniform(0.5, 3.0, (n, m)),
        e=rng.random((n, m)),
        c=rng.normal(size=m**n),
    )
    x = rng.random((40, n))
    x[0] = p.e[:, 0]  # exactly on centres
    y_jax, y_np = _both(p, x)
    np.testing.assert_allclose(y_jax, y_np, rtol=1e-12, atol=1e-14)


def test_gradient_finite_at_centres_and_matches_finite_differences() -> None:
    rng = np.random.default_rng(7)
    n, m = 2, 3
    a = rng.uniform(0.2, 0.5, (n, m))
    b = rng.uniform(1.0, 2.5, (n, m))
    e = rng.random((n, m))
    c = rng.normal(size=m**n)
    x = rng.random((30, n))
    t = rng.random(30)
    with jf.x64():
        xc = x.copy()
        xc[:3] = e[:, :3].T  # samples exactly at MF centres
        g = _grad(a, b, e, c, xc, t)
        assert all(np.all(np.isfinite(np.asarray(v))) for v in g)
        g = [np.asarray(v) for v in _grad(a, b, e, c, x, t)]
        f = jax.jit(_sq_error)
        h = 1e-6
        for k, base in enumerate((a, b, e)):
            for idx in [(0, 0), (1, 2), (0, 1)]:
                plus, minus = [base.copy(), base.copy()]
                plus[idx] += h
                minus[idx] -= h
                args_p = [a, b, e]
                args_m = [a, b, e]
                args_p[k], args_m[k] = plus, minus
                fd = (float(f(*args_p, c, x, t)) - float(f(*args_m, c, x, t))) / (2 * h)
                assert g[k][idx] == pytest.approx(fd, rel=1e-6, abs=1e-8)


@jax.jit
def _manual_grad(a, b, e, c, x, t):  # noqa: ANN001, ANN202
    wn, grad = jf.normalized_firing_and_grad(a, b, e, x)
    return wn, grad(c, t)


@pytest.mark.parametrize("n,m", [(1, 2), (2, 3), (3, 3), (4, 2), (2, 5)])
def test_hand_written_gradient_matches_autodiff(n: int, m: int) -> None:
    rng = np.random.default_rng(100 + n * 10 + m)
    a = rng.uniform(0.15, 0.5, (n, m)) * rng.choice([-1, 1], (n, m))
    b = rng.uniform(0.7, 3.0, (n, m))
    e = rng.random((n, m))
    c = rng.normal(size=m**n)
    x = rng.random((50, n))
    x[0] = e[:, 0]  # a sample exactly at MF centres
    t = rng.random(50)
    with jf.x64():
        wn, g_hand = _manual_grad(a, b, e, c, x, t)
        g_auto = _grad(a, b, e, c, x, t)
        np.testing.assert_allclose(np.asarray(wn), np.asarray(_norm(a, b, e, x)), rtol=1e-14)
    for gh, ga in zip(g_hand, g_auto):
        gh, ga = np.asarray(gh), np.asarray(ga)
        assert np.all(np.isfinite(gh))
        np.testing.assert_allclose(gh, ga, rtol=1e-10, atol=1e-12 * np.abs(ga).max())


def test_membership_far_from_centre_does_not_overflow() -> None:
    a = np.array([[1e-3]])
    b = np.array([[200.0]])  # |z|**(2b) = 1e1200 overflows float64
    e = np.array([[0.0]])
    x = np.array([[1.0]])
    with jf.x64():
        mu = np.asarray(_membership(a, b, e, x))
        g = jax.jit(jax.grad(lambda bb: jf.membership(a, bb, e, x).sum()))(b)
    assert mu[0, 0, 0] == 0.0
    assert np.isfinite(np.asarray(g)).all()


def test_x64_is_local() -> None:
    before = bool(jax.config.jax_enable_x64)
    with jf.x64():
        assert jnp.ones(1).dtype == jnp.float64
    assert bool(jax.config.jax_enable_x64) == before
    assert jnp.ones(1).dtype == (jnp.float64 if before else jnp.float32)


# ---------------------------------------------------------------------------------------------
# genfis1
# ---------------------------------------------------------------------------------------------


def test_genfis1_grid_layout() -> None:
    x = np.array([[0.0, 2.0, -1.0], [1.0, 6.0, 1.0], [0.5, 3.0, 0.0]])
    p = genfis1(x, n_mfs=3)
    np.testing.assert_allclose(p.e, [[0.0, 0.5, 1.0], [2.0, 4.0, 6.0], [-1.0, 0.0, 1.0]])
    np.testing.assert_allclose(p.a, [[0.25] * 3, [1.0] * 3, [0.5] * 3])  # (hi-lo)/(2(m-1))
    assert np.all(p.b == 2.0)
    assert p.c.shape == (27,) and np.all(p.c == 0.0)
    assert p.n_inputs == 3 and p.n_mfs == 3 and p.n_rules == 27
    # neighbouring MFs cross at membership 0.5 midway between centres (a = half spacing)
    mu = p.membership(np.array([[0.25, 3.0, -0.5]]))
    np.testing.assert_allclose(mu[0, :, 0], 0.5)
    np.testing.assert_allclose(mu[0, :, 1], 0.5)


def test_genfis1_explicit_ranges_and_shapes() -> None:
    p = genfis1(np.zeros((1, 2)), n_mfs=4, ranges=np.array([[0.0, 1.0], [0.0, 3.0]]))
    np.testing.assert_allclose(p.e, [[0, 1 / 3, 2 / 3, 1], [0, 1, 2, 3]])
    np.testing.assert_allclose(p.a[:, 0], [1 / 6, 0.5])
    assert p.c.shape == (16,)
    assert rule_mf_indices(2, 4)[5].tolist() == [1, 1]


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"x": np.zeros((5, 2)), "n_mfs": 3}, "empty range"),
        ({"x": np.random.default_rng(0).random((5, 2)), "n_mfs": 1}, "n_mfs"),
        ({"x": np.array([[0.0, np.nan], [1.0, 1.0]]), "n_mfs": 2}, "NaN"),
        ({"x": np.zeros((0, 3)), "n_mfs": 2}, "non-empty"),
        ({"x": None, "n_mfs": 2, "ranges": np.array([[1.0, 0.0]])}, "empty range"),
    ],
)
def test_genfis1_rejects_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(DsgenError, match=match):
        genfis1(**kwargs)
