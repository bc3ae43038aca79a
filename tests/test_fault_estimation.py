"""Fault estimation (10), (11): kernel and literal forms, offline and in the closed loop."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes

from ftc_core import Scenario, estimate_faults, simulate
from ftc_core.fault_estimation import eq10, eq11, input_kernel_weights, state_kernel_weights
from ftc_core.faults import ActuatorFault, FaultModel
from ftc_core.model import PAPER_BODY
from ftc_core.plant import rk4_step

P = PAPER_BODY.coef                     # the paper's coefficients of (2)

TW = 0.1
FA = np.array([0.3, -0.2])


def plant_data(Ts: float, t_end: float, t_fault: float = 0.0):
    """Noise-free states of (2) under a smooth zero-order-hold input and step faults FA at t_fault."""
    t = np.arange(int(round(t_end / Ts)) + 1) * Ts
    u = np.column_stack([0.2 * np.sin(2 * t), -0.1 + 0.1 * np.cos(3 * t)])
    x = np.empty((len(t), 3))
    x[0] = (1.0, 0.2, 2.0)
    F = FaultModel((ActuatorFault(1, "step", FA[0], t_fault), ActuatorFault(2, "step", FA[1], t_fault))).packed
    for k in range(len(t) - 1):
        x[k + 1] = rk4_step(P, F, *x[k], t[k], Ts, u[k, 0], u[k, 1])
    return t, x, u


def test_eq10_eq11_hand_values():
    # (10): 0.5*0.2 + 0.15*1.0 - 0.1 = 0.15; (11): 0.4*0.3 - 0.05*2.0 + 0.1 = 0.12
    assert eq10(P, 0.2, 1.0, 0.1) == pytest.approx(0.15, abs=1e-15)
    assert eq11(P, 0.3, 2.0, -0.1) == pytest.approx(0.12, abs=1e-15)


def test_state_kernel_is_g_and_sums_to_one():
    # g(s) = 6 s (T - s)/T^3 sampled, g_j ~ j (L - j), normalised by sum_j j (L - j) = L (L^2 - 1)/6 = 166650
    g = state_kernel_weights(TW, 1e-3)
    j = np.arange(101)
    assert g == pytest.approx(j * (100 - j) / 166650, rel=1e-12, abs=1e-18)
    assert g.sum() == pytest.approx(1.0, abs=1e-14) and g[0] == 0.0 and g[-1] == 0.0


def test_input_kernel_is_the_exact_integral_of_g():
    # G_j = H(j + 1) - H(j) with H(x) = int_0^x g = 3 x^2/L^2 - 2 x^3/L^3 (in samples); G_0 = 6/L^3 (L/2 - 1/3)
    L = 100
    G = input_kernel_weights(TW, 1e-3)
    x = np.arange(L + 1.0)
    H = 3 * x**2 / L**2 - 2 * x**3 / L**3
    assert len(G) == L                                   # acts on u[k-1-j], j = 0 .. L-1
    assert G == pytest.approx(np.diff(H), rel=1e-12)
    assert G[0] == pytest.approx(6 / L**3 * (L / 2 - 1 / 3), rel=1e-12)
    assert G.sum() == pytest.approx(1.0, abs=1e-14)


def test_kernel_form_exact_for_a_constant_fault():
    # integral g(s) f(t - s) ds = f for a constant f (g sums to 1); the input term is integrated exactly
    # (zero-order hold), the derivative and state-product terms up to the O(Ts^2) quadrature error
    errs = []
    for Ts in (1e-3, 5e-4):
        _, x, u = plant_data(Ts, 1.0)
        fh = estimate_faults(x, u, TW, Ts)
        errs.append(np.max(np.abs(fh[int(round(TW / Ts)):] - FA)))
    assert errs[0] < 1e-7
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)    # second order: exact in the limit Ts -> 0


def test_kernel_form_settles_one_window_after_a_step():
    Ts, ka, L = 1e-3, 500, 100
    _, x, u = plant_data(Ts, 1.0, t_fault=ka * Ts)
    fh = estimate_faults(x, u, TW, Ts)
    assert np.max(np.abs(fh[L:ka])) < 1e-6                       # no fault, no estimate
    assert np.max(np.abs(fh[ka + L:] - FA)) < 1e-6                # settled one window after the step
    assert np.all(np.abs(fh[ka + 1:ka + L - 1]) < np.abs(FA))    # still rising inside the window
    assert np.all(np.diff(fh[ka:ka + L + 1, 0]) > 0)             # monotone: g >= 0
    assert fh[ka + L // 2] == pytest.approx(FA / 2, rel=0.01)     # g symmetric: half way at T/2


def test_current_input_has_weight_zero():
    _, x, u = plant_data(1e-3, 0.3)
    k = 250
    fh = estimate_faults(x[:k + 1], u[:k + 1], TW, 1e-3)
    u2 = u[:k + 1].copy()
    u2[k] += 5.0                                                  # the input being computed from f_hat[k]
    assert estimate_faults(x[:k + 1], u2, TW, 1e-3)[k] == pytest.approx(fh[k], abs=1e-15)
    u2[k - 1] += 1.0                                              # the input applied during the last sample
    G0 = input_kernel_weights(TW, 1e-3)[0]
    assert estimate_faults(x[:k + 1], u2, TW, 1e-3)[k] == pytest.approx(fh[k] - G0, abs=1e-12)


def test_literal_form_uses_the_delayed_derivative():
    # (10), (11) as written read x' at t - T/2 but the input at t: a bias on a time-varying input
    _, x, u = plant_data(1e-3, 1.0)
    lit = estimate_faults(x, u, TW, 1e-3, "literal")
    assert 1e-3 < np.max(np.abs(lit[100:] - FA)) < 0.1


def test_unknown_estimator_rejected():
    _, x, u = plant_data(1e-3, 0.2)
    with pytest.raises(ValueError, match="estimator"):
        estimate_faults(x, u, TW, 1e-3, "spline")


FUZZ = settings(max_examples=100, deadline=None)
SHAPES = st.one_of(array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
                   st.tuples(st.integers(0, 4), st.sampled_from([2, 3])))


@FUZZ
@given(y_shape=SHAPES, u_shape=SHAPES, estimator=st.sampled_from(["kernel", "literal"]))
def test_shapes_of_y_and_u_are_checked_by_name(y_shape, u_shape, estimator):
    # y (n, 3) and u (n, 2), n >= 1, or a ValueError naming them; before, a (1, 3) y was broadcast silently
    y, u = np.ones(y_shape), np.zeros(u_shape)
    if len(y_shape) == 2 and y_shape[0] >= 1 and y_shape[1] == 3 and u_shape == (y_shape[0], 2):
        assert estimate_faults(y, u, 0.01, 1e-3, estimator).shape == u_shape
    else:
        with pytest.raises(ValueError, match=r"^(y|u|y and u) must"):
            estimate_faults(y, u, 0.01, 1e-3, estimator)


@pytest.mark.parametrize("name", ["T_win", "Ts"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, True, None])
def test_non_finite_window_or_sampling_period_is_rejected_by_name(name, value):
    _, x, u = plant_data(1e-3, 0.05)
    with pytest.raises(ValueError, match=rf"^{name} must be a finite real number"):
        estimate_faults(x, u, **({"T_win": TW, "Ts": 1e-3} | {name: value}))


@pytest.mark.parametrize("estimator", ["kernel", "literal"])
def test_offline_equals_closed_loop_after_the_first_window(estimator):
    # the loop starts from a pre-roll window of rest measurements and the rest input, estimate_faults repeats
    # the first sample: they differ only inside the first window
    s = Scenario(estimator=estimator)
    sim = simulate(s)
    fh = estimate_faults(sim.y, sim.u, s.T_win, s.Ts, estimator)
    L = int(round(s.T_win / s.Ts))
    assert np.max(np.abs(fh[L:] - sim.fault_estimate[L:])) < 1e-8
