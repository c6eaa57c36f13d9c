"""Rendering: a headless chase camera, and a clear error for the GUI without a display."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.downhill import LongDownhillEnv
from truckgym.envs.render import DEFAULT_SIZE, display_available


def test_rgb_array_frames_follow_the_truck(make):
    env = make(LongDownhillEnv, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (DEFAULT_SIZE[1], DEFAULT_SIZE[0], 3) and first.dtype == np.uint8
    for _ in range(30):
        env.step(np.array([1.0, -1.0], dtype=np.float32))
    later = env.render()
    assert later.shape == first.shape and later.std() > 10.0
    assert env.metadata["render_fps"] == env.control_hz


def test_no_render_mode_renders_nothing(make):
    env = make(LongDownhillEnv)
    env.reset(seed=0)
    assert env.render() is None


@pytest.mark.skipif(display_available(), reason="a display is available")
def test_human_mode_without_a_display_raises_instead_of_killing_the_process():
    with pytest.raises(RuntimeError, match="needs a display"):
        LongDownhillEnv(render_mode="human")
