"""The constants the env, the controllers and the evaluator share, and the action's meaning."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.agents import controller_base, controllers
from truckgym.envs import spec
from truckgym.envs.roads.alignment import MAX_GRADE
from truckgym.envs.scenario import INITIAL_SPEED_MAX
from truckgym.eval import sweep


def test_the_target_speed_action_asks_for_the_speed_and_back():
    lo, hi = spec.TARGET_SPEED_RANGE
    for v in (10.0, 20.0, 55.0, 100.0, 110.0):
        a = spec.target_action(v)
        assert a.dtype == np.float32 and a.shape == (1,) and -1.0 <= a[0] <= 1.0
        assert spec.target_speed(float(a[0])) * 3.6 == pytest.approx(v, abs=1e-5)
    assert spec.target_action(lo - 5.0)[0] == -1.0 and spec.target_action(hi + 5.0)[0] == 1.0
    assert spec.target_speed(-1.0) * 3.6 == pytest.approx(lo)
    assert spec.target_speed(1.0) * 3.6 == pytest.approx(hi)


def test_every_copy_is_an_import():
    assert spec.MAX_SLOPE_PCT == 100.0 * MAX_GRADE == sweep.MAX_SLOPE_PCT
    assert sweep.SPEED_RANGE is spec.TARGET_SPEED_RANGE is controller_base.TARGET_SPEED_RANGE
    assert controllers.ACTION_MODES is spec.ACTION_MODES
    assert controllers.target_action is spec.target_action
    assert spec.TARGET_SPEED_RANGE[1] == INITIAL_SPEED_MAX
