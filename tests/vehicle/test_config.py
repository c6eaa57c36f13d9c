"""VehicleConfig: presets, payload, derived masses, the generated URDF, bad input."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, PAPER_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.truck import Truck

PRESETS = VehicleConfig.presets()
PAYLOADS = (0.0, 1.0, 1.5)
HZ = 240
EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "my_rigid_6x4.toml"
PRESET_TOML = Path(__file__).resolve().parents[2] / "assets" / "vehicle" / "presets"


def test_presets_are_listed_and_the_defaults_are_among_them():
    assert set(PRESETS) >= {"rigid_6x4_retarder", "rigid_6x4_exhaust"}
    assert DEFAULT_VEHICLE in PRESETS and PAPER_VEHICLE in PRESETS


def test_the_retarder_preset_is_the_project_s_first_truck():
    c = VehicleConfig.from_preset("rigid_6x4_retarder")
    assert c.gross_mass == 25000.0  # exactly: the design axle loads at rated payload
    assert c.axle_loads == (7000.0, 9000.0, 9000.0)
    assert c.endurance_brake_kind == "retarder"
    assert c.endurance_brake_max_power == 400e3
    assert c.driver.mass == 25000.0 and c.driver.wheelbase == 4.78


def _urdf_masses(text: str):
    """(mass [kg], x of the link's inertial origin in the body frame at zero joints [m]) per link,
    from the URDF alone (joint origins chained; every joint in this model is at zero)."""
    root = ET.fromstring(text)
    parent_of, origin_of = {}, {}
    for j in root.iter("joint"):
        child = j.find("child").get("link")
        parent_of[child] = j.find("parent").get("link")
        origin_of[child] = np.array([float(v) for v in j.find("origin").get("xyz").split()])
    out = []
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        pos = np.array([float(v) for v in inertial.find("origin").get("xyz").split()])
        while name in parent_of:
            pos = pos + origin_of[name]
            name = parent_of[name]
        out.append((float(inertial.find("mass").get("value")), pos))
    return out


@pytest.mark.parametrize("payload", PAYLOADS)
@pytest.mark.parametrize("name", PRESETS)
def test_generated_urdf_mass_and_moments_close_with_the_axle_loads(name, payload):
    """Independent of the config's own arithmetic: the URDF's link masses add up to the gross
    mass (0.1 %: the five 1 kg joint links are the only extra mass, 0.04 % of the empty truck)
    and their first moment about the front axle equals that of the axle loads (statics)."""
    c = VehicleConfig.from_preset(name, payload)
    parts = _urdf_masses(c.urdf())
    total = sum(m for m, _ in parts)
    assert total == pytest.approx(c.gross_mass, rel=1e-3)
    moment = sum(m * pos[0] for m, pos in parts)  # [kg m]
    axle_moment = sum(m * ax.x for m, ax in zip(c.axle_loads, c.axles, strict=True))
    assert moment == pytest.approx(axle_moment, rel=2e-3, abs=50.0)


@pytest.mark.parametrize("payload", PAYLOADS)
@pytest.mark.parametrize("name", PRESETS)
def test_settled_wheel_loads_match_the_config_axle_loads(client, name, payload):
    """Settled on a level plane, the tires carry the config's axle loads within 1 %."""
    c = VehicleConfig.from_preset(name, payload)
    truck = Truck(client, PlaneGround(), params=c.body, wheel=c.wheel)
    truck.reset([0.0, 0.0, 0.0], 0.0)
    for _ in range(2 * HZ):
        out = truck.step(0.0, 2000.0)
    axle = out.fz.reshape(-1, 2).sum(axis=1) / G
    np.testing.assert_allclose(axle, c.axle_loads, rtol=0.01)
    assert axle.sum() == pytest.approx(c.gross_mass, rel=0.01)


def test_payload_moves_load_by_the_lever_rule():
    empty, rated, over = (VehicleConfig.from_preset("rigid_6x4_exhaust", f) for f in PAYLOADS)
    assert empty.gross_mass < rated.gross_mass < over.gross_mass
    assert rated.gross_mass - empty.gross_mass == pytest.approx(rated.rated_payload_mass)
    assert over.payload_mass == pytest.approx(1.5 * rated.rated_payload_mass)
    # the payload sits between the front axle and the tandem, nearer the tandem
    d_front = over.axle_loads[0] - rated.axle_loads[0]
    d_rear = over.axle_loads[1] + over.axle_loads[2] - rated.axle_loads[1] - rated.axle_loads[2]
    x_p, _ = rated.body.payload_cg
    x_f, x_t = rated.body.axle_x[0], rated.body.tandem_x
    assert d_front / (d_front + d_rear) == pytest.approx((x_p - x_t) / (x_f - x_t))
    # a heavier load raises the CG: the static stability factor falls
    assert empty.static_stability_factor() > rated.static_stability_factor()
    assert rated.static_stability_factor() > over.static_stability_factor()
    assert over.power_to_weight < rated.power_to_weight < empty.power_to_weight


def test_with_payload_and_coerce():
    c = VehicleConfig.from_preset("rigid_6x4_exhaust")
    assert c.with_payload(1.0) is c
    half = c.with_payload(0.5)
    assert half == VehicleConfig.from_preset("rigid_6x4_exhaust", 0.5)
    assert half.driver.mass == half.gross_mass
    assert VehicleConfig.coerce("rigid_6x4_exhaust", 0.5) == half
    assert VehicleConfig.coerce(half) is half
    assert VehicleConfig.coerce(str(EXAMPLE)).name == "my_rigid_6x4"


def test_the_example_user_toml_loads_with_its_overrides():
    c = VehicleConfig.from_toml(EXAMPLE, payload=1.2)
    base = VehicleConfig.from_preset("rigid_6x4_exhaust", 1.2)
    assert c.name == "my_rigid_6x4" and c.payload == 1.2
    assert c.body.frame_mass == base.body.frame_mass + 400.0
    assert c.axles[2].x == -5.78 and c.driver.wheelbase == pytest.approx(5.08)
    # the design axle loads are the same, so the heavier frame leaves 400 kg less payload
    assert c.rated_payload_mass == pytest.approx(base.rated_payload_mass - 400.0)
    assert c.endurance == base.endurance
    assert ("body", "vehicle/truck.toml") in c.sources


def test_info_reports_what_a_user_needs():
    info = VehicleConfig.from_preset("rigid_6x4_exhaust", 1.2).info()
    assert info["name"] == "rigid_6x4_exhaust" and info["payload"] == 1.2
    assert info["gross_mass"] == pytest.approx(sum(info["axle_loads"]))
    assert info["endurance_brake"] == "exhaust"
    # the exhaust brake at its top speed: 245.1 N m x 2200 rpm
    assert info["endurance_brake_max_power"] == pytest.approx(245.1 * 2200 * math.pi / 30)


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("payload", [-0.01, 1.51, math.nan, math.inf, "a", None, True])
def test_bad_payload_names_the_field_and_range(payload):
    with pytest.raises(ValueError, match=r"payload must be .* \[0, 1\.5\]"):
        VehicleConfig.from_preset("rigid_6x4_retarder", payload)


def test_unknown_preset_names_the_presets():
    with pytest.raises(ValueError, match=r"vehicle must be one of .*rigid_6x4_exhaust"):
        VehicleConfig.from_preset("rigid_8x4")


def _edited(tmp_path, old: str, new: str, count: int = 1) -> Path:
    text = (PRESET_TOML / "rigid_6x4_exhaust.toml").read_text()
    assert old in text, old
    path = tmp_path / "vehicle.toml"
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('layout = "rigid_6x4"', 'layout = "rigid_6x4"\ncolour = "red"', r"unknown field.*colour"),
        (
            "[params.rated_gross_mass]",
            '[params.kerb]\nvalue = 1.0\nunit = "kg"\nsource = "x"\n\n[params.rated_gross_mass]',
            r"unknown field.*kerb",
        ),
        ("[parts]", '[parts]\ntrailer = "vehicle/truck.toml"', r"unknown part.*trailer"),
        ("[parts]", "[paint]\ncolour = 1\n\n[parts]", r"unknown table.*paint"),
        ('tires = "single"', 'tires = "none"', r"axles\[0\]\.tires must be one of"),
        ('suspension = "solid_axle_leaf"', 'suspension = "air"', r"axles\[0\]\.suspension"),
        ("steered = true", 'steered = "yes"', r"axles\[0\]\.steered must be true or false"),
        ("value = 25000.0", "value = 26000.0", r"rated_gross_mass .* does not close"),
        (
            'unit = "kg"\nsource = "reference-data.md',
            'source = "reference-data.md',
            r"rated_gross_mass\] has no 'unit'",
        ),
        ('kind = "exhaust"', 'kind = "turbo"', r"\[endurance_brake\]\.kind must be one of"),
        ('kind = "exhaust"', 'kind = "retarder"', r"unknown fields .* for RetarderParams"),
        (
            "[driver.drive_force_max]",
            '[driver.mass]\nvalue = 1.0\nunit = "kg"\nsource = "x"\n\n[driver.drive_force_max]',
            r"unknown field.*mass.*derived",
        ),
        ('body = "vehicle/truck.toml"', 'body = "vehicle/nothing.toml"', r"\[parts\]\.body"),
        ('body = "vehicle/truck.toml"', 'body = "./nothing.toml"', r"no part file"),
        (
            '[[axles]]\nname = "front"',
            '[overrides.body.wings]\nvalue = 2\nunit = "-"\n'
            'source = "x"\n\n[[axles]]\nname = "front"',
            r"overrides\.body\.wings\] is no field",
        ),
        (
            "steered = true\ndriven = false",
            "steered = true\ndriven = true",
            r"axles\[0\] \(front\): layout 'rigid_6x4' has steered=True, driven=False",
        ),
    ],
)
def test_bad_vehicle_toml_names_the_field(tmp_path, old, new, match):
    with pytest.raises(ValueError, match=match):
        VehicleConfig.from_toml(_edited(tmp_path, old, new))


def test_a_toml_part_with_a_wrong_unit_names_it(tmp_path):
    body = tmp_path / "body.toml"
    text = (PRESET_TOML.parent / "truck.toml").read_text()
    body.write_text(text.replace('unit = "kg m^2"', 'unit = "t m^2"', 1))
    path = _edited(tmp_path, 'body = "vehicle/truck.toml"', 'body = "./body.toml"')
    with pytest.raises(ValueError, match=r"frame_inertia is given in 't m\^2'"):
        VehicleConfig.from_toml(path)


def test_missing_and_invalid_files():
    with pytest.raises(ValueError, match="does not exist"):
        VehicleConfig.from_toml("/nonexistent/vehicle.toml")
    with pytest.raises(ValueError, match="vehicle must be a preset name"):
        VehicleConfig.coerce(3)


def test_axle_groups_of_the_rigid_truck():
    c = VehicleConfig.from_preset("rigid_6x4_retarder")
    assert c.axle_groups == ((0,), (1,), (2,))
    assert c.wheel_groups == ((0, 1), (2, 3), (4, 5))
    assert c.wheels == ("front_l", "front_r", "middle_l", "middle_r", "rear_l", "rear_r")


def test_axle_names_follow_the_layout(tmp_path):
    with pytest.raises(ValueError, match=r"layout 'rigid_6x4' names its axles"):
        VehicleConfig.from_toml(_edited(tmp_path, 'name = "middle"', 'name = "drive1"'))
