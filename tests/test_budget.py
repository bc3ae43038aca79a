"""The work of a run (ftc_core.budget): FIR taps filtered directly, estimated work, the limit simulate holds it to."""
import pytest

from ftc_core import ESTIMATORS, Scenario, simulate
from ftc_core.budget import MAX_WORK, SAMPLE_WORK, WORK_PARAMETERS, check_work, direct_taps, estimated_work
from ftc_core.scenario import ParameterError

SMALL = dict(T_end=2.0, t_start=0.0, Tf=1.0)          # 2 s at Ts = 1 ms: 2001 samples


@pytest.mark.parametrize("estimator, T_win, taps", [
    ("kernel", 0.1, 0),                                # every channel quadratic: all on moment sums
    ("literal", 0.1, 4),                               # the four state and input channels have one tap each
    ("jacobi1", 0.1, 2 * 101 + 2 * 100),               # state channels L + 1 = 101 taps, input channels L = 100
    ("savgol", 0.1, 2 * 101 + 2 * 100),
    ("savgol", 0.05, 2 * 51 + 2 * 50),                 # half the window, half the taps
    ("ekf", 0.1, 0)])                                  # recursive: a fixed cost per sample
def test_direct_taps_are_those_of_the_channels_not_on_moment_sums(estimator, T_win, taps):
    s = Scenario(estimator=estimator, T_win=T_win)
    assert direct_taps(s) == taps
    assert direct_taps(Scenario(T_win=T_win), estimator) == taps                   # by name, over the scenario's
    assert direct_taps(Scenario(T_win=T_win), ESTIMATORS[estimator]) == taps       # as an object


def test_estimated_work_is_samples_times_sample_work_and_taps_times_passes():
    small = Scenario(**SMALL, estimator="savgol")
    assert SAMPLE_WORK == 100
    assert estimated_work(small) == 2001 * (100 + 402) == 1_004_502
    assert estimated_work(small.copy(replan=True)) == 3 * 1_004_502              # one pass more per actuator
    assert estimated_work(small.copy(estimator="kernel")) == 2001 * 100
    assert estimated_work(small.copy(estimator="kernel", replan=True)) == 3 * 2001 * 100
    assert estimated_work(small, "kernel") == 2001 * 100                         # the estimator argument wins
    assert estimated_work(small.frozen()) == 1_004_502
    assert estimated_work(small.copy(Ts=2e-3, T_win=0.1)) == 1001 * (100 + 2 * 51 + 2 * 50)


def test_check_work_passes_up_to_the_limit_and_names_what_sets_the_work_above_it():
    small = Scenario(**SMALL, estimator="savgol")
    check_work(small, 1_004_502)                                                 # at the limit: accepted
    with pytest.raises(ParameterError) as err:
        check_work(small, 1_004_501)
    assert str(err.value) == (
        "the run's estimated work 1e+06 exceeds max_work = 1e+06 multiply-adds (T_end/Ts = 2000 samples x "
        "(100 + 402 taps of the 'savgol' estimator's direct FIR channels, T_win/Ts = 100)): shorten T_end or "
        "T_win, raise Ts, choose estimator='kernel', or raise the limit (simulate(..., max_work=...), "
        "ftc_core.budget.MAX_WORK, --max-work)")
    assert err.value.names == WORK_PARAMETERS == ("T_end", "Ts", "T_win", "estimator", "replan")
    with pytest.raises(ParameterError, match=r"T_win/Ts = 100\) x 3 passes \(replan\)\): shorten"):
        check_work(small.copy(replan=True), 2e6)
    with pytest.raises(ParameterError, match="taps of the 'jacobi1' estimator's"):            # by the form's name
        check_work(small.copy(estimator="kernel"), 1e6, ESTIMATORS["jacobi1"])
    check_work(Scenario(**SMALL), None)                                                       # MAX_WORK = 1e10
    with pytest.raises(ParameterError, match=r"max_work = 1e\+10 "):
        check_work(Scenario(Ts=1e-5, T_win=5.0, estimator="savgol"))
    assert MAX_WORK == 10_000_000_000


@pytest.mark.parametrize("max_work", [0, -1.0, True, "1e9", float("nan"), [1e9]])
def test_check_work_refuses_a_limit_that_is_not_a_positive_number(max_work):
    with pytest.raises(ValueError, match=r"^max_work must be a positive number, got "):
        check_work(Scenario(**SMALL), max_work)


def test_a_run_over_the_work_limit_is_refused_before_it_starts():
    # the direct FIR channels of 'savgol' at Ts = 1e-5, T_win = 5 s: 4e12 multiply-adds, hours
    s = Scenario(Ts=1e-5, T_win=5.0, estimator="savgol")
    assert estimated_work(s) > 1e12
    with pytest.raises(ValueError, match=r"estimated work 4e\+12 exceeds max_work = 1e\+10 .*T_win/Ts = 500000"):
        simulate(s)
    small = Scenario(**SMALL, estimator="savgol")                # 402 direct taps x 2001 samples
    with pytest.raises(ValueError, match="max_work = 1e\\+06"):
        simulate(small, max_work=1e6)
    assert simulate(small, max_work=2e6).status == "ok"
