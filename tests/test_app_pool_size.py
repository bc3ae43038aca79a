"""The pool's size policy (app/pool_size.py): towards the burst the class needed, within the memory budget."""
import pytest

from app.pool_size import PAGE_MB, largest_burst, target_size


def test_the_largest_burst_counts_arrivals_within_one_window():
    assert largest_burst([]) == 0
    assert largest_burst([5.0]) == 1
    assert largest_burst([0.0, 59.9, 60.0, 61.0], window_s=60.0) == 3      # [59.9, 119.9) holds the last three
    assert largest_burst([30.0, 0.0, 10.0, 20.0], window_s=15.0) == 2      # any order
    assert largest_burst([1.0] * 30, window_s=1.0) == 30                    # thirty at once


def test_after_a_burst_the_pool_grows_to_what_the_class_needed():
    hall = [0.6 * k for k in range(100)]                   # 100 students over 60 s
    assert target_size(hall, now=120.0, budget_mb=10_000, floor=30) == 100
    assert target_size([0.0, 1.0], now=120.0, budget_mb=10_000, floor=30) == 30   # the floor stays


def test_the_budget_caps_the_pool_floor_included():
    hall = [0.6 * k for k in range(100)]
    assert target_size(hall, now=120.0, budget_mb=45 * PAGE_MB + 1) == 45
    assert target_size([], now=0.0, budget_mb=2 * PAGE_MB, floor=30) == 2
    assert target_size(hall, now=120.0, budget_mb=0) == 0


def test_an_old_burst_is_forgotten():
    hall = [0.6 * k for k in range(100)]
    assert target_size(hall, now=5 * 3600.0, budget_mb=10_000, floor=10, horizon_s=4 * 3600.0) == 10
    later = [5 * 3600.0 + k for k in range(12)]                            # a smaller class now
    assert target_size(hall + later, now=5 * 3600.0 + 20, budget_mb=10_000, horizon_s=4 * 3600.0) == 12


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"budget_mb": -1.0}, "budget_mb"), ({"budget_mb": float("inf")}, "budget_mb"),
    ({"page_mb": 0.0}, "page_mb"), ({"floor": -1}, "floor"), ({"floor": 2.5}, "floor"),
    ({"window_s": 0.0}, "window_s"), ({"horizon_s": -5.0}, "horizon_s")])
def test_bad_settings_are_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        target_size([1.0, 2.0], now=3.0, **{"budget_mb": 100.0, **kwargs})
