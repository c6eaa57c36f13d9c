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


def test_rgb_array_loads_the_terrain_at_the_first_render_and_leaves_the_physics_alone(make):
    """The mesh (about 1 s and 120 MB per road that PyBullet never frees) is loaded only when a
    frame is asked for, once per road; rendering every step changes the trajectory by rounding
    only (the display wheels' angle enters Bullet's mass matrix: 3e-7 after 15 steps)."""
    quiet = make(LongDownhillEnv)
    shown = make(LongDownhillEnv, render_mode="rgb_array")
    a = np.array([0.4, -1.0], dtype=np.float32)
    for env in (quiet, shown):
        env.reset(seed=3)
    assert shown._terrain.mesh is None  # reset alone (SB3's make_vec_env default) loads no mesh
    for _ in range(15):
        o1, r1, *_ = quiet.step(a)
        o2, r2, *_ = shown.step(a)
        shown.render()
        np.testing.assert_allclose(o2, o1, rtol=1e-5, atol=1e-5)
        assert r2 == pytest.approx(r1, rel=1e-6, abs=1e-9)
    terrain = shown._terrain.mesh
    assert terrain is not None
    shown.reset(seed=3)  # the same scenario: the same road and mesh
    shown.render()
    assert shown._terrain.mesh is terrain
