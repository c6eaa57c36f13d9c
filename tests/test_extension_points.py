"""The five extension points, each added from outside the package as one file's worth of code
plus one registry entry (docs/architecture.md, "Extension points"): a tire model, a road preset
registered as an env id, a reward term, a vehicle and a controller. Every registration is
undone after its test (the ``registries`` fixture), so no other test sees a toy."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from truckgym.agents.controllers import CONTROLLERS, make_controller, register_controller
from truckgym.envs.downhill import CustomRoadEnv
from truckgym.envs.reward import TERM_FUNCTIONS, TERM_WEIGHTS, TERMS, register_reward_term
from truckgym.envs.roads import GradeSection, RoadSpec, RoughnessSpec, tangent
from truckgym.envs.rollout import rollout
from truckgym.envs.spec import target_action
from truckgym.envs.tires import (
    TIRE_MODEL_FACTORIES,
    TireModel,
    WheelParams,
    WheelSet,
    make_tire_model,
    register_tire_model,
)
from truckgym.envs.tires.lugre import Linearization
from truckgym.envs.vehicle.config import VehicleConfig

ROAD_ID = "truckgym_toys/ToyGrade-v0"


@pytest.fixture
def registries():
    """Put every registry back as it was (order included) after the test."""
    saved = [
        (d, dict(d)) for d in (TIRE_MODEL_FACTORIES, TERM_FUNCTIONS, TERM_WEIGHTS, CONTROLLERS)
    ]
    yield
    for d, before in saved:
        d.clear()
        d.update(before)
    gym.registry.pop(ROAD_ID, None)


@pytest.fixture
def make():
    made = []

    def _make(factory, *args, **kwargs):
        made.append(factory(*args, **kwargs))
        return made[-1]

    yield _make
    for env in made:
        env.close()


# ---------------------------------------------------------------------- 1. a tire model
class LinearBrush(TireModel):
    """The brush tire's linear range: F_x = c_x F_z s_x, F_y = c_y F_z s_y, M_z = 0, with the
    slips s = v_r / max(|v_x|, v_low) (no friction limit, no state)."""

    def __init__(
        self, n_tires: int, params=None, c_x: float = 8.0, c_y: float = 6.0, v_low: float = 1.0
    ):
        self.n, self.c_x, self.c_y, self.v_low = n_tires, c_x, c_y, v_low

    def reset(self, mask=None) -> None:
        """Stateless."""

    def linearize(self, dt, vrx, vry, omega_r, fz, patch_length, theta) -> Linearization:
        den = np.maximum(np.abs(omega_r - vrx), self.v_low)  # [m/s] the hub speed, frozen
        a = np.zeros((2, self.n))
        b = np.stack([self.c_x / den, self.c_y / den])
        return Linearization(a, b, fz, patch_length, np.ones(self.n), dt, {})

    def commit(self, lin, vrx, vry):
        fx, fy = self.forces(lin, vrx, vry)
        return fx, fy, np.zeros_like(fx)


def test_a_tire_model_gives_its_closed_form_steady_slip_on_a_wheel_set(registries):
    register_tire_model("linear_brush", LinearBrush)
    wheel = WheelParams.from_asset()
    ws = WheelSet(make_tire_model("linear_brush", 1, c_x=8.0), wheel)
    assert ws.backend == "numpy" and isinstance(ws.model, LinearBrush)
    vx, vy, fz, drive = 20.0, 0.5, 30e3, 3000.0  # [m/s, m/s, N, N m]
    ws.reset(omega=vx / wheel.radius)
    for _ in range(2000):  # 8 s at 250 Hz: the spin settles where r F_x = T - T_rolling
        step = ws.step(1.0 / 250.0, vx, vy, fz, 0.2, drive_torque=drive)
    fx = (drive - wheel.rolling_resistance * fz * wheel.radius) / wheel.radius  # [N]
    assert step.fx[0] == pytest.approx(fx, rel=1e-9)
    assert step.slip_ratio[0] == pytest.approx(fx / (8.0 * fz), rel=1e-9)  # s_x = F_x / (c_x F_z)
    assert step.fy[0] == pytest.approx(-6.0 * fz * vy / vx, rel=1e-12)  # v_ry = -v_y
    with pytest.raises(ValueError, match="name 'linear_brush' is taken"):
        register_tire_model("linear_brush", LinearBrush)
    with pytest.raises(ValueError, match="factory must be callable"):
        register_tire_model("other", "LinearBrush")


def test_a_tire_model_drives_the_vehicle_of_an_env(registries, make):
    register_tire_model("linear_brush", LinearBrush)
    env = make(
        CustomRoadEnv,
        _toy_grade(),
        tire_model="linear_brush",
        action_mode="target_speed",
        initial_speed_range=(40.0, 40.0),
    )
    states = []
    env.on_substep = states.append
    env.reset(seed=0)
    assert isinstance(env.vehicle.truck.wheels.model, LinearBrush)
    for _ in range(3):
        env.step(target_action(40.0))
    t = states[-1].tires
    assert np.all(np.abs(t.vx) > 10.0) and np.all(t.fz > 10e3)
    # every wheel, every step: the linear brush's closed form (|v_x| > v_low and 0.1 m/s)
    assert t.fx == pytest.approx(8.0 * t.fz * t.slip_ratio, rel=1e-9, abs=1e-6)
    assert t.fy == pytest.approx(-6.0 * t.fz * t.vy / np.abs(t.vx), rel=1e-9, abs=1e-6)


# ---------------------------------------------------------------------- 2. a road preset
def _toy_grade(slope: float = 0.04) -> RoadSpec:
    """A toy preset: 100 m level, 200 m at -``slope``, 100 m level, straight and smooth."""
    return RoadSpec(
        horizontal=(tangent(400.0),),
        vertical=(GradeSection(100.0, 0.0), GradeSection(200.0, -slope), GradeSection(100.0, 0.0)),
        roughness=RoughnessSpec.default(road_class=None),
        surface="dry_asphalt",
        name=f"toy grade {100 * slope:g} %",
    )


def test_a_road_preset_registered_as_an_env_id_is_made_and_stepped(registries):
    gym.register(
        ROAD_ID,
        entry_point="truckgym.envs.downhill:CustomRoadEnv",
        max_episode_steps=4,
        kwargs={"road_spec": _toy_grade()},
    )
    env = gym.make(ROAD_ID, initial_speed_range=(40.0, 40.0))
    try:
        assert isinstance(env.unwrapped, CustomRoadEnv)
        _, info = env.reset(seed=0)
        assert info["descent"]["start"] == 100.0 and info["descent"]["end"] == 300.0
        assert info["descent"]["grade"] < 0.0
        out = [env.step(np.zeros(2, dtype=np.float32)) for _ in range(4)]
        assert [o[3] for o in out] == [False, False, False, True]  # the registered time limit
        assert not any(o[2] for o in out)
        assert 0.0 < out[0][4]["station"] < out[-1][4]["station"] < 100.0
    finally:
        env.close()


# ---------------------------------------------------------------------- 3. a reward term
def toy_distance(w, s, e) -> float:
    """A toy term: its weight per metre travelled in the step."""
    return w.extra["toy_distance"] * s.distance


def test_a_reward_term_appears_in_the_info_with_its_weight(registries, make):
    register_reward_term("toy_distance", toy_distance, default_weight=0.5)
    env = make(
        CustomRoadEnv,
        _toy_grade(),
        initial_speed_range=(40.0, 40.0),
        reward_weights={"toy_distance": 2.0, "progress": 1.0},
    )
    assert env.unwrapped._weights.extra == {"toy_distance": 2.0}
    env.reset(seed=0)
    for _ in range(2):
        _, reward, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    terms = info["reward_terms"]
    assert tuple(terms) == (*TERMS, "toy_distance")
    # progress = w_p ds / v_ref with w_p = 1 and v_ref = 80 km/h: the same ds, weighted by 2
    assert terms["toy_distance"] == pytest.approx(2.0 * terms["progress"] * 80.0 / 3.6, rel=1e-12)
    assert terms["toy_distance"] > 0.0
    assert reward == pytest.approx(sum(terms.values()), rel=1e-12)
    with pytest.raises(ValueError, match="default_weight must be a finite number >= 0"):
        register_reward_term("bad", toy_distance, default_weight=-1.0)


# ---------------------------------------------------------------------- 4. a vehicle
TOY_VEHICLE = """\
[vehicle]
name = "toy_6x4"
description = "test: rigid_6x4_retarder with 500 kg more frame"
layout = "rigid_6x4"

[parts]
body = "vehicle/truck.toml"
brakes = "vehicle/brakes.toml"
driveline = "vehicle/driveline.toml"
endurance_brake = "vehicle/endurance/hydrodynamic_retarder.toml"
driver = "vehicle/driver.toml"
wheel = "tires/truck_315_80R22.5_wheel.toml"
road_loads = "vehicle/resistance.toml"

[endurance_brake]
kind = "retarder"

[overrides.body.frame_mass]
value = {frame_mass}
unit = "kg"
source = "test: 500 kg more than vehicle/truck.toml"

[[axles]]
name = "front"
unit = "truck"
tires = "single"
steered = true
driven = false
braked = true
suspension = "solid_axle_leaf"

[[axles]]
name = "middle"
unit = "truck"
tires = "single"
steered = false
driven = true
braked = true
suspension = "tandem_bogie_leaf"

[[axles]]
name = "rear"
unit = "truck"
tires = "single"
steered = false
driven = true
braked = true
suspension = "tandem_bogie_leaf"

[params.rated_gross_mass]
value = 25000.0
unit = "kg"
source = "as rigid_6x4_retarder"

[driver.drive_force_max]
value = 60000.0
unit = "N"
source = "as rigid_6x4_retarder"

[driver.drive_power_max]
value = 250000.0
unit = "W"
source = "as rigid_6x4_retarder"

[driver.retarder_force_max]
value = 17000.0
unit = "N"
source = "as rigid_6x4_retarder"

[driver.brake_force_max]
value = 125000.0
unit = "N"
source = "as rigid_6x4_retarder"
"""


def test_a_vehicle_from_a_toml_file_drives_an_env(tmp_path, make):
    base = VehicleConfig.from_preset("rigid_6x4_retarder")
    path = tmp_path / "toy_6x4.toml"
    path.write_text(TOY_VEHICLE.format(frame_mass=base.body.frame_mass + 500.0))
    cfg = VehicleConfig.from_toml(path, payload=0.5)
    assert cfg.name == "toy_6x4" and cfg.payload == 0.5
    # the same rated gross mass: 500 kg more curb mass is 500 kg less rated payload
    assert cfg.curb_mass == pytest.approx(base.curb_mass + 500.0, abs=1e-9)
    assert cfg.rated_payload_mass == pytest.approx(base.rated_payload_mass - 500.0, abs=1e-9)
    assert cfg.gross_mass == pytest.approx(cfg.curb_mass + 0.5 * cfg.rated_payload_mass)
    env = make(
        CustomRoadEnv,
        _toy_grade(),
        vehicle=str(path),
        payload=0.5,
        initial_speed_range=(40.0, 40.0),
    )
    _, info = env.reset(seed=0)
    assert info["vehicle"]["name"] == "toy_6x4"
    assert info["vehicle"]["gross_mass"] == pytest.approx(cfg.gross_mass)
    _, _, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert not terminated and info["speed"] > 0.0


# ---------------------------------------------------------------------- 5. a controller
class HoldSpeed:
    """A toy controller: a constant target speed [km/h], in ``target_speed`` mode."""

    action_mode = "target_speed"

    def __init__(self, speed: float = 50.0):
        self.speed, self.resets = float(speed), []
        self.name = f"hold:{self.speed:g}"

    def reset(self, seed=None) -> None:
        self.resets.append(seed)

    def act(self, obs, info) -> np.ndarray:
        return target_action(self.speed)


def test_a_controller_by_name_drives_a_rollout(registries, make):
    register_controller("hold", HoldSpeed)
    ctrl = make_controller("hold:45")
    assert isinstance(ctrl, HoldSpeed) and ctrl.speed == 45.0 and ctrl.name == "hold:45"
    env = make(
        CustomRoadEnv, _toy_grade(), action_mode="target_speed", initial_speed_range=(40.0, 40.0)
    )
    rec = rollout(env, ctrl, seed=3, max_steps=3)
    assert ctrl.resets == [3] and rec.steps == 3 and rec.reason == "timeout"
    assert rec.info["speed"] > 0.0
    with pytest.raises(ValueError, match="name 'hold' is taken"):
        register_controller("hold", HoldSpeed)
    with pytest.raises(ValueError, match="name must be an identifier"):
        register_controller("my.hold", HoldSpeed)


def test_the_registries_are_back_to_the_built_ins():
    """Runs after the others in this file: the fixtures undid every registration."""
    assert "linear_brush" not in TIRE_MODEL_FACTORIES and "hold" not in CONTROLLERS
    assert tuple(TERM_FUNCTIONS) == TERMS and not TERM_WEIGHTS
    assert ROAD_ID not in gym.registry
