"""The shared config checks: what they accept, and messages that name the field and the value."""

from __future__ import annotations

import math

import pytest

from panama.utils.validate import (
    require_bool,
    require_in,
    require_int,
    require_number,
    require_range,
)


def test_accepted_values_come_back():
    assert require_int("x.n", 3, 1) == 3
    assert require_number("x.v", 2) == 2.0 and isinstance(require_number("x.v", 2), float)
    assert require_number("x.h", math.inf, positive=True, allow_inf=True) == math.inf
    assert require_range("x.p", 1.0, 0.0, 1.0, "(]") == 1.0
    assert require_in("x.mode", "a", ("a", "b")) == "a"
    assert require_bool("x.on", False) is False


@pytest.mark.parametrize(
    ("check", "message"),
    [
        (lambda: require_int("EnvConfig.num_agents", 0, 1),
         "EnvConfig.num_agents must be an int >= 1, got 0"),
        (lambda: require_int("demos.episodes", 2.5, 1), "demos.episodes must be an int >= 1, got 2.5"),
        (lambda: require_int("demos.seed", True, 0), "demos.seed must be an int >= 0, got True"),
        (lambda: require_number("W.fc_hz", "2e9"), "W.fc_hz must be a number, got '2e9'"),
        (lambda: require_number("W.fc_hz", math.inf), "W.fc_hz must be a finite number, got inf"),
        (lambda: require_number("W.h", -1.0, positive=True), "W.h must be > 0, got -1.0"),
        (lambda: require_number("W.loss", -1, nonneg=True), "W.loss must be >= 0, got -1"),
        (lambda: require_range("E.swap", 1.5, 0.0, 1.0), "E.swap must be in [0, 1], got 1.5"),
        (lambda: require_range("S.rho", 1.0, 0.0, 1.0, "[)"), "S.rho must be in [0, 1), got 1.0"),
        (lambda: require_range("a.gamma", 0.0, 0.0, 1.0, "(]"), "a.gamma must be in (0, 1], got 0.0"),
        (lambda: require_range("P.rho", 1, 0.0, 1.0, "()"), "P.rho must be in (0, 1), got 1"),
        (lambda: require_in("W.los_mode", "magic", ("raycast", "all_los")),
         "W.los_mode must be one of ('raycast', 'all_los'), got 'magic'"),
        (lambda: require_bool("demos.enabled", 1), "demos.enabled must be a bool, got 1"),
    ],
)
def test_messages_name_the_field_and_the_value(check, message: str):
    with pytest.raises(ValueError) as err:
        check()
    assert str(err.value) == message


def test_unknown_bounds_are_a_programming_error():
    with pytest.raises(ValueError, match="bounds"):
        require_range("x", 0.5, 0.0, 1.0, "[[")
