"""Noise-aware fault detection from the fault estimates."""
import numpy as np
import pytest

from ftc_core import Scenario, detect_faults, simulate
from ftc_core.derivative import derivative_weights
from ftc_core.detection import DETECT_SIGMAS, SETTLE_WINDOWS, thresholds


def test_thresholds_from_the_noise_gain():
    # std(f_hat_i) ~ M_i * (noise / sqrt 3) * ||w||, M = (0.5, 0.4); times DETECT_SIGMAS
    gain = np.sqrt(np.sum(derivative_weights(0.1, 1e-3) ** 2))       # 3.4377 (~ sqrt(11.82))
    assert gain == pytest.approx(3.4377, abs=1e-3)
    expected = DETECT_SIGMAS * np.array([0.5, 0.4]) * 0.01 / np.sqrt(3) * gain
    np.testing.assert_allclose(thresholds(0.01, 0.1, 1e-3), expected)


def _record(step_at=2.0, amplitude=0.3, actuator=0, noise_std=0.005, seed=0):
    t = np.arange(0, 5.0, 1e-3)
    f = np.random.default_rng(seed).normal(0.0, noise_std, (len(t), 2))
    f[t >= step_at, actuator] += amplitude
    return t, f


def test_detects_a_step_and_settles_two_windows_later():
    t, f = _record()
    (d,) = detect_faults(t, f, noise=0.01, T_win=0.1, Ts=1e-3)
    assert d.actuator == 0
    assert 2.0 <= d.t_d < 2.01
    assert d.t_r == pytest.approx(d.t_d + SETTLE_WINDOWS * 0.1)
    assert d.amplitude == pytest.approx(0.3, abs=0.005)


def test_is_causal():
    t, f = _record()
    (d,) = detect_faults(t, f, 0.01, 0.1, 1e-3)
    g = f.copy()
    g[t > d.t_r, 0] = 5.0                               # anything after t_r
    (e,) = detect_faults(t, g, 0.01, 0.1, 1e-3)
    assert (e.t_d, e.t_r, e.amplitude) == (d.t_d, d.t_r, d.amplitude)


def test_a_fault_that_has_not_settled_is_not_reported():
    t, f = _record(step_at=4.95)
    assert detect_faults(t, f, 0.01, 0.1, 1e-3) == []


@pytest.mark.parametrize("seed", range(5))
def test_no_false_alarm_in_a_fault_free_closed_loop(seed):
    s = Scenario(fa1=0.0, fa2=0.0, seed=seed)
    sim = simulate(s)
    assert detect_faults(sim.t, sim.fault_estimate, s.noise, s.T_win, s.Ts) == []


def test_default_faults_are_detected_in_the_closed_loop():
    s = Scenario()
    sim = simulate(s)
    d1, d2 = detect_faults(sim.t, sim.fault_estimate, s.noise, s.T_win, s.Ts)
    assert (d1.actuator, d2.actuator) == (0, 1)
    assert s.ta1 <= d1.t_d <= s.ta1 + s.T_win and s.ta2 <= d2.t_d <= s.ta2 + s.T_win
    assert d1.amplitude == pytest.approx(s.fa1, rel=0.05)
    assert d2.amplitude == pytest.approx(s.fa2, rel=0.05)
