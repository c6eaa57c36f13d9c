"""The truck body in PyBullet with our tires: statics, coast-down, braking, parking."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G, TruckParams
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ, Truck
from truckgym.envs.vehicle.urdf import build_urdf

HZ = DEFAULT_PHYSICS_HZ


def test_urdf_is_generated_from_the_config_and_cached_per_text(tmp_path):
    from truckgym.envs.vehicle.config import VehicleConfig
    from truckgym.envs.vehicle.urdf import urdf_file

    cfg = VehicleConfig.from_preset("rigid_6x4_retarder")
    path = urdf_file(cfg.body)
    assert Path(path).read_text() == cfg.urdf() == build_urdf(cfg.body)
    assert urdf_file(cfg.body) == path  # one file per distinct text
    assert urdf_file(cfg.with_payload(0.5).body) != path


def test_full_load_mass_distribution_is_derived_from_the_axle_loads():
    p = TruckParams.from_asset()
    assert p.gross_mass == pytest.approx(25000.0)
    assert 10000 < p.payload_mass < 15000  # [kg] a 25 t rigid truck carries 12-15 t
    assert p.axle_x[2] < p.payload_cg[0] < p.axle_x[0]
    assert 0.4 < p.static_stability_factor() < 0.8


@pytest.mark.parametrize("model", ["lugre", "lugre_lumped", "magic_formula"])
def test_static_wheel_loads_match_the_design_axle_loads(client, model):
    truck = Truck(client, PlaneGround(), tire_model=model)
    truck.reset([0.0, 0.0, 0.0], 0.0)
    for _ in range(2 * HZ):
        out = truck.step(0.0, 2000.0)
    axle = np.array([out.fz[:2].sum(), out.fz[2:4].sum(), out.fz[4:].sum()]) / G
    np.testing.assert_allclose(axle, TruckParams.from_asset().axle_loads, rtol=0.01)
    # at rest; the Magic Formula cannot hold still: its offsets S_Hx, S_Vy push at zero slip
    # and with the slip floored at v_low it drifts at S_H v_low ~ 1-3 mm/s
    drift = 1e-3 if model.startswith("lugre") else 5e-3  # [m/s]
    assert np.max(np.abs(truck.base_state()[2])) < drift


def _run_straight(truck, seconds, drive=0.0, brake=0.0, stop_below=None):
    v, x = [], []
    for _ in range(round(seconds * HZ)):
        truck.step(drive, brake)
        ref, _, vel, _, _ = truck.base_state()
        v.append(float(np.linalg.norm(vel)))
        x.append(ref.copy())
        if stop_below is not None and vel[0] < stop_below:
            break
    return np.array(v), np.array(x)


def test_coast_down_on_a_3_percent_grade_matches_the_closed_form(client):
    """Neutral, no brakes: a = g (sin - f_r cos) M / (M + sum J / r^2). The rolling mass
    factor (1.7 %) is part of the oracle; aerodynamic drag is not applied by the body model."""
    grade = 0.03
    truck = Truck(client, PlaneGround(grade))
    truck.reset([0.0, 0.0, 0.0], 0.0, speed=10.0, pitch=np.arctan(grade))
    v, _ = _run_straight(truck, 12.0)
    i0, i1 = 5 * HZ, len(v) - 1
    a = (v[i1] - v[i0]) / ((i1 - i0) / HZ)
    p, w = truck.p, truck.wheel
    th = np.arctan(grade)
    m = p.gross_mass
    r_e = truck.r0 - truck.design_wheel_load.mean() / truck.k_tire / 3
    a_ref = (
        G * (np.sin(th) - w.rolling_resistance * np.cos(th)) * m / (m + 6 * w.spin_inertia / r_e**2)
    )
    assert a == pytest.approx(a_ref, rel=0.01)  # 1 %: radius and load-transfer effects


@pytest.mark.parametrize(
    ("theta", "model"), [(1.0, "lugre"), (0.15, "lugre"), (1.0, "magic_formula")]
)
def test_full_braking_locks_and_never_beats_adhesion(client, lugre_params, theta, model):
    """Brakes far beyond the lock limit on all wheels from 20 m/s: the wheels lock, the truck
    slides, and its deceleration lies between the model's sliding friction at 20 m/s and its
    static (LuGre) or peak (Pac2002) friction, times theta."""
    from truckgym.envs.tires import MagicFormulaParams, mf_forces
    from truckgym.envs.tires._math import stribeck

    truck = Truck(client, PlaneGround(0.0, theta), tire_model=model)
    truck.reset([0.0, 0.0, 0.0], 0.0, speed=20.0)
    v, x = _run_straight(truck, 30.0, brake=30000.0, stop_below=0.05)
    p = lugre_params
    if model == "lugre":
        lo = theta * stribeck(p.mu_cx, p.mu_sx, p.v_s, p.alpha_s, 20.0)
        hi = theta * p.mu_sx + p.delta2_x * 20.0
    else:
        mf = MagicFormulaParams.from_asset()
        lo = -theta * float(mf_forces(mf, -1.0, 0.0, mf.fz_nominal)[0]) / mf.fz_nominal * 0.95
        hi = theta * mf.coeffs["PDX1"] * 1.1  # the peak grows as the load falls (PDX2 < 0)
    n = HZ // 10
    window = (v[:-n] - v[n:]) / 0.1 / G  # [g] over 0.1 s
    assert np.max(window) <= hi
    mean = 20.0**2 / (2 * (x[-1, 0] - x[0, 0])) / G  # [g]
    assert lo < mean < hi
    # straight: LuGre is symmetric; Pac2002's S_Vy offset pushes a sliding tire sideways
    assert abs(x[-1, 1]) < (0.02 if model == "lugre" else 0.25)  # [m]


@pytest.fixture(scope="module")
def lugre_params():
    from truckgym.envs.tires import LuGreParams

    return LuGreParams.from_asset()


@pytest.mark.slow
def test_parked_on_a_10_percent_grade_creeps_less_than_1_cm_in_60_s(client):
    grade = 0.10
    truck = Truck(client, PlaneGround(grade))
    truck.reset([0.0, 0.0, 0.0], 0.0, pitch=np.arctan(grade))
    park = np.array([0, 0, 1, 1, 1, 1]) * 40000.0  # [N m] spring brakes on the tandem
    _, x = _run_straight(truck, 60.0, brake=park)
    assert np.linalg.norm(x[-1] - x[0]) < 0.01  # [m] includes the bristles' pre-sliding set
    assert np.linalg.norm(x[-1] - x[HZ]) < 1e-3  # [m] after the first second: no creep


def test_deterministic(client):
    runs = []
    for _ in range(2):
        truck = Truck(client, PlaneGround(0.02))
        truck.reset([0.0, 0.0, 0.0], 0.0, speed=15.0)
        _, x = _run_straight(truck, 1.0, drive=np.array([0, 0, 1, 1, 1, 1]) * 800.0)
        runs.append(x)
        truck.remove()
    np.testing.assert_array_equal(runs[0], runs[1])


def test_bad_input(client, tmp_path):
    with pytest.raises(ValueError, match="tire_model"):
        Truck(client, PlaneGround(), tire_model="rubber")
    broken = build_urdf().replace('<link name="wheel_rr">', '<link name="wheel_xx">')
    broken = broken.replace('<child link="wheel_rr"/>', '<child link="wheel_xx"/>')
    path = tmp_path / "broken.urdf"
    path.write_text(broken)
    with pytest.raises(ValueError, match="wheel_rr"):
        Truck(client, PlaneGround(), urdf_path=str(path))
    truck = Truck(client, PlaneGround())
    truck.reset([0.0, 0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="brake_torque"):
        truck.step(0.0, -1.0)
    with pytest.raises(ValueError, match="speed"):
        truck.reset([0.0, 0.0, 0.0], 0.0, speed=-3.0)
    with pytest.raises(ValueError, match="grade"):
        PlaneGround(grade=0.5)
    with pytest.raises(ValueError, match=r"steer_servo.*\[0.5, 200\] Hz"):
        TruckParams.from_asset(steer_servo=(0.1, 1.0))
