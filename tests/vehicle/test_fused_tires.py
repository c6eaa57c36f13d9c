"""The fused vehicle step (``_step.tire_step``) with the lumped LuGre and Magic Formula tires
against the numpy reference: the same vehicle, road and controls, once through the compiled
one-call step and once step by step with ``WheelSet(backend="numpy")``.

The two paths read the wheel hubs differently (the carriers' states and fixed offsets against
PyBullet's wheel link states), which differ by rounding; PyBullet's step carries those along.
Over 120 steps (0.5 s: drive, retarder, a brake application, a slight steer) the trajectories
agree to 1e-9 m and the tire forces to 1e-9 of the largest load (we measured 7e-15 m and
5e-10 N).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.roads import Road, paper_road
from truckgym.envs.tires import WheelSet, _fast
from truckgym.envs.vehicle.vehicle import Controls, Vehicle

N_STEPS = 120


@pytest.fixture(scope="module")
def road():
    return Road.build(paper_road(slope=0.06, road_class="B"), np.random.default_rng(0))


def _run(road, model, fused):
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        v = Vehicle(cid, road, tire_model=model)
        t = v.truck
        if not fused:  # the numpy reference, step by step
            t.wheels = WheelSet(t.wheels.model, t.wheel, n_iter=t.wheels.n_iter, backend="numpy")
            t.fused = None
        pos, yaw = road.pose(20.0)
        v.reset(pos, yaw, speed=15.0)
        assert (t.fused is not None) == fused
        assert t.wheels.backend == ("numba" if fused else "numpy")
        rows = []
        for i in range(N_STEPS):
            s = v.step(
                Controls(
                    throttle=0.3 if i < 60 else 0.0,
                    brake=0.4 if i > 90 else 0.0,
                    retarder=0.7 if i > 70 else 0.0,
                    steer=0.01,
                )
            )
            tr = s.tires
            rows.append(np.concatenate([s.position, tr.fx, tr.fy, tr.fz, tr.mz, tr.omega]))
        return np.array(rows), t.wheels.kernel_kind
    finally:
        pb.disconnect(physicsClientId=cid)


@pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")
@pytest.mark.parametrize(
    ("model", "kind"),
    [("lugre_lumped", _fast.KIND_LUMPED), ("magic_formula", _fast.KIND_MAGIC_FORMULA)],
)
def test_the_fused_step_follows_the_numpy_reference(road, model, kind):
    ref, _ = _run(road, model, fused=False)
    got, got_kind = _run(road, model, fused=True)
    assert got_kind == kind
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got[:, :3], ref[:, :3], rtol=0, atol=1e-9)  # [m]
    n = (ref.shape[1] - 3) // 5
    fz_max = np.max(ref[:, 3 + 2 * n : 3 + 3 * n])  # [N]
    for k, (name, scale) in enumerate(
        (("fx", fz_max), ("fy", fz_max), ("fz", fz_max), ("mz", fz_max * 0.24), ("omega", 100.0))
    ):
        a, b = ref[:, 3 + k * n : 3 + (k + 1) * n], got[:, 3 + k * n : 3 + (k + 1) * n]
        assert np.max(np.abs(a - b)) < 1e-9 * scale, name
    # the run loaded the tires: kN forces, braking at the end
    fx = ref[:, 3 : 3 + n]
    assert np.max(np.abs(fx)) > 1000.0 and fx[-10:].sum() < 0.0
