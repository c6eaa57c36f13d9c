"""The compiled coupled-wheel kernel agrees with the numpy reference implementation."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.tires import DistributedLuGre, LumpedLuGre, WheelSet, _fast


@pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")
@pytest.mark.parametrize("n_elements", [4, 16])
def test_kernel_matches_the_numpy_path_through_traction_braking_locking_and_lift_off(
    lugre, wheel, n_elements
):
    rng = np.random.default_rng(3)
    ref = WheelSet(DistributedLuGre(lugre, 6, n_elements), wheel, backend="numpy")
    fast = WheelSet(DistributedLuGre(lugre, 6, n_elements), wheel, backend="numba")
    for ws in (ref, fast):
        ws.reset(omega=37.0)
    worst = 0.0
    for k in range(1500):
        vx = 20.0 - k * 0.012 + rng.uniform(-0.1, 0.1, 6)  # slows down to a stop
        vy = rng.uniform(-0.5, 0.5, 6)
        fz = rng.uniform(0.0, 45000.0, 6)
        fz[k % 6] = 0.0 if k % 40 == 0 else fz[k % 6]  # wheels leave the road now and then
        drive = rng.uniform(-2000.0, 3000.0, 6)
        brake = (k > 700) * rng.uniform(0.0, 30000.0, 6)  # locks some wheels
        theta = rng.uniform(0.2, 1.2, 6)
        args = (1 / 240, vx, vy, fz, 0.24, drive, brake, theta)
        a, b = ref.step(*args, radius=0.536), fast.step(*args, radius=0.536)
        for name in ("fx", "fy", "mz", "omega", "friction_torque"):
            x, y = getattr(a, name), getattr(b, name)
            worst = max(worst, float(np.max(np.abs(x - y) / (1.0 + np.abs(x)))))
        np.testing.assert_array_equal(a.locked, b.locked)
    # the kernel sums in another order and uses the O(N) sweep: rounding differences only
    assert worst < 1e-8
    np.testing.assert_allclose(fast.model.z, ref.model.z, atol=1e-12)


def test_backend_selection(lugre, mf, wheel):
    from truckgym.envs.tires import MagicFormulaTire
    from truckgym.envs.tires.lugre import Linearization, TireModel

    assert WheelSet(DistributedLuGre(lugre, 2), wheel).backend == (
        "numba" if _fast.AVAILABLE else "numpy"
    )
    for model, kind in (
        (DistributedLuGre(lugre, 2), _fast.KIND_DISTRIBUTED),
        (LumpedLuGre(lugre, 2), _fast.KIND_LUMPED),
        (MagicFormulaTire(mf, 2), _fast.KIND_MAGIC_FORMULA),
    ):
        ws = WheelSet(model, wheel)
        assert ws.backend == "numba" and ws.kernel_kind == kind
        ws = WheelSet(model, wheel, backend="numpy")
        assert ws.backend == "numpy" and ws.kernel_kind is None and ws.kernel_tables is None

    class Other(TireModel):  # a registered model: no compiled kernel
        n = 2

        def reset(self, mask=None):
            pass

        def linearize(self, dt, vrx, vry, omega_r, fz, patch_length, theta):
            zero = np.zeros((2, 2))
            return Linearization(zero, zero, fz, patch_length, np.ones(2), dt, {})

    assert WheelSet(Other(), wheel).backend == "numpy"
    with pytest.raises(ValueError, match="backend"):
        WheelSet(Other(), wheel, backend="numba")
    with pytest.raises(ValueError, match="backend"):
        WheelSet(LumpedLuGre(lugre, 2), wheel, backend="cuda")
