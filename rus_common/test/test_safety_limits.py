"""The hard speed limits: one definition in consistent units, never laxer than the two copies
it replaced. (Each reader checks it reads these objects in its own tests: rus_common may not
import them.)"""

from __future__ import annotations

import math

import pytest

from rus_common import safety_limits as lim

# The values the two packages kept before they shared this module: a new value may only be
# stricter (the supervisor's 0.2618 rad/s was a rounding of 15 deg/s, 15.0002 deg/s).
WAS_LINEAR_M_S = 0.02
WAS_ANGULAR_RAD_S = min(0.2618, math.radians(15.0))


def test_units_agree() -> None:
    assert lim.HARD_MAX_LINEAR_SPEED_MM_S == pytest.approx(lim.HARD_MAX_LINEAR_SPEED_M_S * 1e3)
    assert lim.HARD_MAX_ANGULAR_SPEED_RAD_S == pytest.approx(
        math.radians(lim.HARD_MAX_ANGULAR_SPEED_DEG_S), rel=1e-15)


def test_never_laxer_than_before() -> None:
    assert lim.HARD_MAX_LINEAR_SPEED_M_S <= WAS_LINEAR_M_S
    assert lim.HARD_MAX_ANGULAR_SPEED_RAD_S <= WAS_ANGULAR_RAD_S
