"""The library's checks of arguments that are not Scenario parameters (ftc_core.arguments.require)."""
import pytest

from ftc_core import FrozenScenario, RigidBody, Scenario
from ftc_core.arguments import require


def test_require_accepts_a_value_of_the_kind_or_of_one_of_the_kinds():
    class Body(RigidBody):
        pass

    assert require("body", RigidBody(), RigidBody) is None
    assert require("body", Body(), RigidBody) is None                   # a subclass is one
    assert require("scenario", Scenario().frozen(), (Scenario, FrozenScenario)) is None
    assert require("max_work", 2.5, (int, float)) is None


@pytest.mark.parametrize("value, kind, message", [
    (None, RigidBody, "body must be a RigidBody, got NoneType None"),
    ("abc", (Scenario, FrozenScenario), "body must be a Scenario or FrozenScenario, got str 'abc'"),
    (3, (float, str, list), "body must be a float or str or list, got int 3"),
    ({"Tf": 6.0}, Scenario, "body must be a Scenario, got dict {'Tf': 6.0}"),
    ("2", (int, float), "body must be an int or float, got str '2'"),
    (2, (Exception,), "body must be an Exception, got int 2")])
def test_require_raises_a_type_error_naming_the_argument_the_kinds_and_the_value(value, kind, message):
    with pytest.raises(TypeError) as err:
        require("body", value, kind)
    assert str(err.value) == message and not isinstance(err.value, ValueError)


def test_require_shows_at_most_80_characters_of_the_value():
    with pytest.raises(TypeError) as err:
        require("sim", "x" * 200, RigidBody)
    assert str(err.value) == "sim must be a RigidBody, got str '" + "x" * 79
