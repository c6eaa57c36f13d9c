"""Reading a vehicle TOML into a :class:`~truckgym.envs.vehicle.config.VehicleConfig`: parts,
overrides, axles, the rated mass and the driver's design capacities, every error naming the
field (the format: ``config.py``'s docstring)."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from functools import lru_cache
from pathlib import Path

from truckgym.assets import load_toml
from truckgym.envs.params import from_table
from truckgym.envs.tires import WheelParams
from truckgym.envs.vehicle.brakes import BrakeParams
from truckgym.envs.vehicle.config import (
    _AXLE_KEYS,
    _PARTS,
    _TOP_KEYS,
    BODIES,
    PRESET_DIR,
    SUSPENSIONS,
    TIRES,
    AxleConfig,
    VehicleConfig,
)
from truckgym.envs.vehicle.driveline import DrivelineParams
from truckgym.envs.vehicle.driver_params import DESIGN_FIELDS, DriverParams
from truckgym.envs.vehicle.endurance import ENDURANCE_KINDS
from truckgym.envs.vehicle.params import PAYLOAD_RANGE
from truckgym.envs.vehicle.resistance import RoadLoadParams


def payload_fraction(payload) -> float:
    try:
        f = float(payload)
    except (TypeError, ValueError):
        f = math.nan
    lo, hi = PAYLOAD_RANGE
    if isinstance(payload, bool) or not lo <= f <= hi:
        raise ValueError(
            f"payload must be a fraction of the rated payload in [{lo:g}, {hi:g}], got {payload!r}"
        )
    return f


@lru_cache(maxsize=32)
def preset(name: str, payload: float) -> VehicleConfig:
    rel = f"{PRESET_DIR}/{name}.toml"
    return build(load_toml(rel), rel, None, payload)


def _read_part(ref: str, where: str, base: Path | None) -> tuple[dict, str]:
    if not isinstance(ref, str) or not ref:
        raise ValueError(f"{where}: a part must be a file name, got {ref!r}")
    if ref.startswith(("./", "../")) or Path(ref).is_absolute():
        if base is None:
            raise ValueError(f"{where}: packaged presets name packaged parts, got {ref!r}")
        path = (base / ref).resolve() if not Path(ref).is_absolute() else Path(ref)
        try:
            return tomllib.loads(path.read_text()), str(path)
        except FileNotFoundError as exc:
            raise ValueError(f"{where}: no part file {str(path)!r}") from exc
    try:
        return load_toml(ref), ref
    except FileNotFoundError as exc:
        raise ValueError(f"{where}: {exc}") from exc


def _value(entry, where: str, want_unit: str) -> float:
    if not isinstance(entry, dict) or "value" not in entry:
        raise ValueError(f"{where} needs a 'value'")
    if "unit" not in entry:
        raise ValueError(f"{where} has no 'unit' (expected {want_unit!r})")
    if entry["unit"] != want_unit:
        raise ValueError(f"{where} is given in {entry['unit']!r}, expected {want_unit!r}")
    if not entry.get("source"):
        raise ValueError(f"{where} has no 'source'")
    return entry["value"]


def build(doc: dict, where: str, base: Path | None, payload: float) -> VehicleConfig:
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown table(s) {unknown}; allowed {sorted(_TOP_KEYS)}")
    head = doc.get("vehicle") or {}
    for key in ("name", "layout"):
        if not isinstance(head.get(key), str):
            raise ValueError(f"{where}: [vehicle].{key} is missing")
    unknown = sorted(set(head) - {"name", "description", "layout"})
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown} in [vehicle]")
    parts = doc.get("parts") or {}
    allowed = {*_PARTS, "endurance_brake"}
    unknown, missing = sorted(set(parts) - allowed), sorted(allowed - set(parts))
    if unknown:
        raise ValueError(
            f"{where}: unknown part(s) {unknown} in [parts]; allowed {sorted(allowed)}"
        )
    if missing:
        raise ValueError(f"{where}: [parts] lacks {missing}")
    overrides = doc.get("overrides") or {}
    bad = sorted(set(overrides) - allowed)
    if bad:
        raise ValueError(f"{where}: [overrides] names unknown part(s) {bad}")
    sources = []

    def part(name: str, cls, **extra):
        text, src = _read_part(parts[name], f"{where}: [parts].{name}", base)
        sources.append((name, src))
        entries = dict(text.get("params", {}))
        for key, entry in (overrides.get(name) or {}).items():
            if key not in entries and key not in {f.name for f in dataclasses.fields(cls)}:
                raise ValueError(f"{where}: [overrides.{name}.{key}] is no field of {cls.__name__}")
            entries[key] = entry
        return from_table(cls, entries, f"{src} ([parts].{name})", **extra)

    if head["layout"] not in BODIES:
        raise ValueError(
            f"{where}: [vehicle].layout must be one of {sorted(BODIES)}, got {head['layout']!r}"
        )
    body = part("body", BODIES[head["layout"]], payload_fraction=payload)
    brakes = part("brakes", BrakeParams)
    driveline = part("driveline", DrivelineParams)
    wheel = part("wheel", WheelParams)
    road_loads = part("road_loads", RoadLoadParams)

    kind_table = doc.get("endurance_brake") or {}
    kind = kind_table.get("kind")
    if kind not in (*ENDURANCE_KINDS, "none"):
        raise ValueError(
            f"{where}: [endurance_brake].kind must be one of {[*ENDURANCE_KINDS, 'none']}, "
            f"got {kind!r}"
        )
    if sorted(set(kind_table) - {"kind"}):
        raise ValueError(f"{where}: [endurance_brake] takes only 'kind'")
    if kind == "none":
        if parts["endurance_brake"] != "none":
            raise ValueError(f"{where}: [parts].endurance_brake must be 'none' for kind 'none'")
        endurance = None
    else:
        endurance = part("endurance_brake", ENDURANCE_KINDS[kind])

    axles = _axles(doc.get("axles"), where, body)
    params = doc.get("params") or {}
    unknown = sorted(set(params) - {"rated_gross_mass"})
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown} in [params]")
    if "rated_gross_mass" not in params:
        raise ValueError(f"{where}: [params.rated_gross_mass] is missing")
    rated = float(_value(params["rated_gross_mass"], f"{where}: [params.rated_gross_mass]", "kg"))

    design = doc.get("driver") or {}
    units = {f.name: f.metadata.get("unit") for f in dataclasses.fields(DriverParams)}
    unknown, missing = (
        sorted(set(design) - set(DESIGN_FIELDS)),
        sorted(set(DESIGN_FIELDS) - set(design)),
    )
    if unknown:
        raise ValueError(
            f"{where}: unknown field(s) {unknown} in [driver]; allowed {list(DESIGN_FIELDS)} "
            "(the driver's design mass is the gross mass, derived)"
        )
    if missing:
        raise ValueError(f"{where}: [driver] lacks {missing}")
    caps = {k: _value(v, f"{where}: [driver.{k}]", units[k]) for k, v in design.items()}
    driver = part(
        "driver",
        DriverParams,
        mass=body.gross_mass,
        wheelbase=body.axle_x[0] - body.tandem_x,
        **caps,
    )
    return VehicleConfig(
        name=head["name"],
        description=str(head.get("description", "")),
        layout=head["layout"],
        body=body,
        brakes=brakes,
        driveline=driveline,
        endurance=endurance,
        driver=driver,
        wheel=wheel,
        road_loads=road_loads,
        axles=axles,
        rated_gross_mass=rated,
        sources=tuple(sources),
    )


def _axles(table, where: str, body) -> tuple[AxleConfig, ...]:
    if not isinstance(table, list) or not table:
        raise ValueError(f"{where}: [[axles]] is missing (one table per axle, front to rear)")
    xs, tracks = body.axle_positions, body.axle_tracks
    if len(table) != len(xs):
        raise ValueError(f"{where}: [[axles]] lists {len(table)} axles, the body places {len(xs)}")
    out = []
    for k, ax in enumerate(table):
        w = f"{where}: axles[{k}]"
        unknown, missing = sorted(set(ax) - _AXLE_KEYS), sorted(_AXLE_KEYS - set(ax))
        if unknown:
            raise ValueError(f"{w}: unknown field(s) {unknown}; allowed {sorted(_AXLE_KEYS)}")
        if missing:
            raise ValueError(f"{w}: lacks {missing}")
        if ax["tires"] not in TIRES:
            raise ValueError(
                f"{w}.tires must be one of {list(TIRES)} (an axle has tires), got {ax['tires']!r}"
            )
        if ax["suspension"] not in SUSPENSIONS:
            raise ValueError(
                f"{w}.suspension must be one of {list(SUSPENSIONS)}, got {ax['suspension']!r}"
            )
        for flag in ("steered", "driven", "braked"):
            if not isinstance(ax[flag], bool):
                raise ValueError(f"{w}.{flag} must be true or false, got {ax[flag]!r}")
        out.append(
            AxleConfig(
                name=str(ax["name"]),
                unit=str(ax["unit"]),
                x=float(xs[k]),
                track=float(tracks[k]),
                tires=ax["tires"],
                steered=ax["steered"],
                driven=ax["driven"],
                braked=ax["braked"],
                suspension=ax["suspension"],
            )
        )
    names = [a.name for a in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{where}: axle names must be unique, got {names}")
    return tuple(out)


__all__ = ["build", "payload_fraction", "preset"]
