"""The estimators side by side: the comparison table, its definitions, and orderings measured on several seeds."""
from dataclasses import replace

import numpy as np
import pytest

from ftc_core import ESTIMATORS, Scenario, compare_estimators
from ftc_core.fault_estimation import EstimatorForm
from ftc_core.compare import COLUMNS, comparison_table, estimator_runs, step_response

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def tables():
    return {seed: compare_estimators(Scenario(seed=seed), repeats=1) for seed in SEEDS}


def test_one_row_per_estimator_with_the_columns(tables):
    table = tables[0]
    assert list(table.index) == list(ESTIMATORS) and table.index.name == "estimator"
    assert tuple(table.columns) == COLUMNS
    assert (table["run_time"] > 0).all()
    fir_and_ekf = table.drop(index="literal")
    assert np.isfinite(fir_and_ekf.drop(columns="verdict").to_numpy(dtype=float)).all()


def test_a_selection_in_its_order():
    table = compare_estimators(Scenario(T_end=12.0), estimators=["ekf", "kernel"], repeats=0)
    assert list(table.index) == ["ekf", "kernel"] and (table["run_time"] > 0).all()


def test_a_form_of_ones_own_beside_the_named_ones():
    # an EstimatorForm that no name in ESTIMATORS refers to: its row is named by the form, and it gives
    # the numbers of the registered form it is built like
    mine = EstimatorForm("mine", ESTIMATORS["jacobi1"].build)
    table = compare_estimators(Scenario(T_end=12.0), estimators=[mine, "jacobi1"], repeats=0)
    assert list(table.index) == ["mine", "jacobi1"]
    numbers = table.drop(columns=["run_time", "verdict"])
    assert np.array_equal(numbers.loc["mine"].to_numpy(dtype=float), numbers.loc["jacobi1"].to_numpy(dtype=float),
                          equal_nan=True)


@pytest.mark.parametrize("kwargs, match", [(dict(estimators=["spline"]), "estimators"),
                                           (dict(estimators=["kernel", ESTIMATORS["kernel"]]), "distinct"),
                                           (dict(estimators=[]), "estimators"), (dict(repeats=-1), "repeats"),
                                           (dict(repeats=1.5), "repeats")])
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        compare_estimators(Scenario(), **kwargs)


def test_the_kernels_step_response_is_the_documented_one(tables):
    # g symmetric on one window: half the step at T_win / 2 (+ the held sample), settled within one window,
    # no overshoot (g >= 0); the EKF is tuned to the same half-rise time
    kernel, ekf = tables[0].loc["kernel"], tables[0].loc["ekf"]
    assert kernel["delay"] == pytest.approx(0.051, abs=1e-9)
    assert kernel["settling"] <= 0.1 and kernel["overshoot"] < 1e-4
    assert ekf["delay"] == pytest.approx(0.05, abs=2e-3)
    assert ekf["overshoot"] == pytest.approx(np.exp(-np.pi), abs=0.01)     # second-order Butterworth: 4.3 %


def test_step_response_of_a_delayed_ramp():
    # a hand-made run: the estimate ramps from 0 to the step in 0.1 s, starting 0.02 s after it
    runs = estimator_runs(Scenario(T_end=8.0, fa2=0.0), estimators=["kernel"], repeats=1)
    sim = runs["kernel"].noise_free
    t = sim.t
    ramp = np.clip((t - 4.02) / 0.1, 0.0, 1.0) * 0.3
    fake = replace(sim, fault_estimate=np.column_stack([ramp, np.zeros_like(t)]))
    delay, settling, overshoot = step_response(fake)
    assert delay == pytest.approx(0.07, abs=1.5e-3) and settling == pytest.approx(0.118, abs=1.5e-3)
    assert overshoot == 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_orderings_measured_on_several_seeds(tables, seed):
    t = tables[seed]
    # noise of the fault estimate: EKF < kernel < Jacobi N = 1 < Savitzky-Golay (newest sample) < literal
    for col in ("noise_std_1", "noise_std_2"):
        assert list(t[col].sort_values().index) == ["ekf", "kernel", "jacobi1", "savgol", "literal"], col
    # delay, the other way round among the FIR forms; the EKF within 2 ms of the kernel form by its tuning
    assert t.loc["savgol", "delay"] < t.loc["jacobi1", "delay"] < t.loc["kernel", "delay"]
    # the EKF's model-based F2' leaves the smallest steady error; the literal form misses the target
    assert t.loc["ekf", "steady_error"] < t.loc["kernel", "steady_error"]
    assert t["steady_error"].idxmax() == "literal"
    assert list(t["verdict"]) == ["tracked", "failed", "saturated", "saturated", "tracked"]
    assert t.loc["literal", "false_alarms"] > 100 and (t.drop(index="literal")["false_alarms"] == 0).all()
    assert (t.drop(index="literal")["detection_delay"] < 0.04).all()


def test_the_table_can_be_rebuilt_from_the_runs():
    s = Scenario(T_end=12.0, seed=4)
    runs = estimator_runs(s, estimators=["kernel", "savgol"], repeats=1)
    a, b = comparison_table(runs), comparison_table(runs)
    assert a.drop(columns="run_time").equals(b.drop(columns="run_time"))
    assert runs["savgol"].sim.params["estimator"] == "savgol" and runs["savgol"].noise_free.params["noise"] == 0.0
