"""Eq. (1) as a sampled FIR filter and the Jacobi family of algebraic derivative estimators."""
import numpy as np
import pytest

from ftc_core.derivative import derivative_weights, jacobi_estimator

TS, TW = 1e-3, 0.1
L = 100                                    # T_win / Ts


def _fir(w, y):
    """Estimate at the last sample: sum_j w[j] y[k - j]."""
    return float(np.dot(w, y[::-1][: len(w)]))


def _ages(n_taps, Ts=TS):
    return np.arange(n_taps) * Ts          # s_j = j Ts: y[k - j] = y(t - s_j)


def test_eq1_weights_sum_to_zero():
    # a constant has zero derivative
    assert derivative_weights(TW, TS).sum() == pytest.approx(0.0, abs=1e-12)


def test_eq1_exact_on_lines():
    w = derivative_weights(TW, TS)
    s = _ages(L + 1)
    y = (3.0 - 2.5 * (5.0 - s))[::-1]       # y(t) = 3 - 2.5 t sampled at t = 5 - s; y' = -2.5
    assert _fir(w, y) == pytest.approx(-2.5, abs=1e-12)


def test_eq1_on_quadratics_returns_the_derivative_half_a_window_back():
    # y(t) = 1 + 2 t + 7 t^2 at t_k = 5: y'(t_k - T/2) = 2 + 14 (5 - 0.05) = 71.3, exactly; the plain trapezoid
    # would be off by the factor (1 + 2 Ts^2 / T^2): the weights correct that moment error
    w = derivative_weights(TW, TS)
    t = 5.0 - _ages(L + 1)[::-1]
    assert _fir(w, 1 + 2 * t + 7 * t**2) == pytest.approx(71.3, abs=1e-9)


def test_corrected_weights_are_the_trapezoid_over_its_slope_error():
    # trapezoid of (1): w_j = -6/T^3 (2 s_j - T) c_j Ts, c = (1/2, 1, ..., 1, 1/2). On y = -b s (slope b) it
    # returns b 6/T^3 Ts sum c_j (2 s_j - T) s_j = b 6/T^3 (T^3/6 + T Ts^2/3) = b (1 + 2 Ts^2/T^2) (the trapezoid
    # error of int (2s^2 - T s) ds is Ts^2/12 [4 s - T]_0^T = T Ts^2/3); dividing by that factor makes lines exact
    s, c = _ages(L + 1), np.ones(L + 1)
    c[[0, -1]] = 0.5
    trap = -6.0 / TW**3 * (2 * s - TW) * c * TS
    assert derivative_weights(TW, TS) == pytest.approx(trap / (1 + 2 * TS**2 / TW**2), rel=1e-12, abs=1e-15)
    assert derivative_weights(TW, TS)[0] == pytest.approx(3 * TS / TW**2 / 1.0002, rel=1e-12)  # w_0 = 0.29994


def test_noise_gain_and_monte_carlo():
    # std of the estimate = sigma sqrt(sum w^2); continuous limit sum w^2 = Ts int (6/T^3)^2 (2s - T)^2 ds
    # = 12 Ts / T^3 = 12, and uniform +-0.01 noise has sigma = 0.01/sqrt(3): 0.02 (0.0198 with the samples)
    est = jacobi_estimator(TW, TS)
    sigma = 0.01 / np.sqrt(3)
    std = sigma * est.noise_gain
    assert est.noise_gain == pytest.approx(np.sqrt(np.sum(est.weights**2)))
    assert std == pytest.approx(0.0198, abs=1e-4)
    assert std == pytest.approx(0.01 / np.sqrt(3) * np.sqrt(12 * TS / TW**3), rel=0.01)
    noise = np.random.default_rng(1).uniform(-0.01, 0.01, 200_000)
    mc = est.apply(noise)[L:]              # after the first window (no padding)
    assert mc.std() == pytest.approx(std, rel=0.03)


def test_eq1_is_the_minimal_jacobi_estimator():
    est = jacobi_estimator(TW, TS)
    assert np.array_equal(est.weights, derivative_weights(TW, TS))
    # (1) reads y' at the middle of the window: the root of P2'(u) = 3u, tau = 1/2
    assert est.delay == pytest.approx(TW / 2, abs=1e-12)
    assert (est.alpha, est.beta, est.N, est.n, est.exactness) == (1.0, 1.0, 0, 1, 2)


@pytest.mark.parametrize("N", [1, 2])
def test_truncation_order_adds_exactness(N):
    # degree n + N fit plus one at the reading age: N = 1 is exact on cubics, N = 2 on quartics
    est = jacobi_estimator(TW, TS, N=N)
    assert est.exactness == N + 2
    t_k = 2.0
    t = t_k - _ages(L + 1)[::-1]
    p = np.polynomial.Polynomial(np.arange(1.0, N + 4))              # degree N + 2
    assert _fir(est.weights, p(t)) == pytest.approx(p.deriv()(t_k - est.delay), rel=1e-9)
    q = np.polynomial.Polynomial(np.r_[np.zeros(N + 3), 1.0])         # degree N + 3: not exact any more
    assert abs(_fir(est.weights, q(t)) - q.deriv()(t_k - est.delay)) > 1e-6


def test_n1_N1_delay_is_the_legendre_root():
    # uniform weight (alpha = beta = n = 1), degree-2 fit: extra exactness where P3'(u) = (15 u^2 - 3)/2 = 0,
    # u = -1/sqrt(5), tau = (1 - 1/sqrt(5))/2 = 0.2764 in the continuous limit
    est = jacobi_estimator(TW, TS, N=1)
    assert est.delay == pytest.approx(TW * (1 - 1 / np.sqrt(5)) / 2, rel=2e-3)


def test_second_derivative_exact_on_cubics():
    # n = 2 (alpha = beta = 2): uniform weight, degree-2 fit, read where P3''(u) = 15 u = 0, tau = 1/2
    est = jacobi_estimator(TW, TS, alpha=2, beta=2, n=2)
    assert est.exactness == 3 and est.delay == pytest.approx(TW / 2, abs=1e-12)
    t_k = 3.0
    t = t_k - _ages(L + 1)[::-1]
    y = 0.5 - t + 2 * t**2 - 0.7 * t**3                            # y'' = 4 - 4.2 t
    assert _fir(est.weights, y) == pytest.approx(4 - 4.2 * (t_k - TW / 2), rel=1e-8)
    assert est.weights.sum() == pytest.approx(0.0, abs=1e-6)


def test_zero_delay_costs_one_degree():
    est = jacobi_estimator(TW, TS, tau=0.0)
    assert est.delay == 0.0 and est.exactness == 1
    t = 1.0 - _ages(L + 1)[::-1]
    assert _fir(est.weights, 4 * t - 1) == pytest.approx(4.0, abs=1e-10)


def test_cutoff_positive_and_increasing_with_N():
    cutoffs = [jacobi_estimator(TW, TS, N=N).cutoff for N in range(4)]
    assert cutoffs[0] > 0 and np.all(np.diff(cutoffs) > 0)
    assert cutoffs[-1] < 0.5 / TS                                     # below Nyquist


def test_cutoff_is_the_3db_point():
    # |H(f)| / (2 pi f) = 1/sqrt(2) at the cutoff, ~1 at low frequency
    est = jacobi_estimator(TW, TS)
    j = np.arange(len(est.weights))

    def ratio(f):
        return abs(np.exp(-2j * np.pi * f * j * TS) @ est.weights) / (2 * np.pi * f)

    assert ratio(est.cutoff) == pytest.approx(1 / np.sqrt(2), rel=1e-6)
    assert ratio(0.01) == pytest.approx(1.0, rel=1e-4)


def test_apply_pads_with_the_first_sample_and_handles_columns():
    est = jacobi_estimator(TW, TS)
    y = np.column_stack([np.full(300, 2.0), 0.5 * np.arange(300) * TS])
    d = est.apply(y)
    assert d.shape == y.shape
    assert d[:, 0] == pytest.approx(np.zeros(300), abs=1e-12)            # constant
    assert d[L:, 1] == pytest.approx(np.full(300 - L, 0.5), abs=1e-10)   # a ramp, once the window is full


@pytest.mark.parametrize("kwargs, name", [
    (dict(n=0), "n"), (dict(n=1.5), "n"), (dict(N=-1), "N"), (dict(N=0.5), "N"),
    (dict(alpha=0.5), "alpha"), (dict(beta=0.5), "beta"), (dict(tau=1.5), "tau"),
    (dict(T_win=0.001), "T_win"), (dict(Ts=0.0), "Ts"), (dict(T_win=0.003, N=3), "T_win")])
def test_invalid_parameters_raise_naming_them(kwargs, name):
    args = dict(T_win=TW, Ts=TS) | kwargs
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        jacobi_estimator(**args)
