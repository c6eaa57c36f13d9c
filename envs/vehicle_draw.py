"""Which vehicle an episode drives: a fixed one, or one drawn per episode (the env's
``vehicle``, ``payload``, ``vehicle_choices`` and ``payload_range`` arguments)."""

from __future__ import annotations

import math

import numpy as np

from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.params import PAYLOAD_RANGE


class VehicleDraw:
    """The env's vehicle arguments, validated; :meth:`draw` picks an episode's vehicle.

    With neither ``vehicle_choices`` nor ``payload_range`` every episode drives ``vehicle`` at
    ``payload`` and the RNG is not touched (so a fixed vehicle does not shift the episode's
    other draws). Otherwise the vehicle is drawn uniformly from ``vehicle_choices`` and the
    payload uniformly from ``payload_range``, in that order."""

    def __init__(self, vehicle, payload, vehicle_choices, payload_range):
        self.default = VehicleConfig.coerce(vehicle, payload)
        self.choices = None
        if vehicle_choices is not None:
            if isinstance(vehicle_choices, (str, VehicleConfig)) or not len(vehicle_choices):
                raise ValueError(
                    "vehicle_choices must be a non-empty sequence of preset names or "
                    f"VehicleConfigs, got {vehicle_choices!r}"
                )
            self.choices = tuple(VehicleConfig.coerce(v, payload) for v in vehicle_choices)
        self.payload_range = None
        if payload_range is not None:
            self.payload_range = _range(payload_range)
        configs = self.choices or (self.default,)
        gears = {c.driveline.n_gears for c in configs}
        if len(gears) != 1:
            raise ValueError(
                "vehicle_choices must share one gear count (the observation's gear bound), got "
                f"{sorted(gears)}"
            )
        self.n_gears = gears.pop()

    @property
    def randomised(self) -> bool:
        return self.choices is not None or self.payload_range is not None

    def draw(self, rng: np.random.Generator) -> VehicleConfig:
        if not self.randomised:
            return self.default
        config = self.default
        if self.choices is not None:
            config = self.choices[int(rng.integers(len(self.choices)))]
        if self.payload_range is not None:
            lo, hi = self.payload_range
            config = config.with_payload(float(rng.uniform(lo, hi)))
        return config


def _range(value) -> tuple[float, float]:
    lo_ok, hi_ok = PAYLOAD_RANGE
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"payload_range must be (lo, hi), got {value!r}") from exc
    if not (math.isfinite(lo) and math.isfinite(hi) and lo_ok <= lo <= hi <= hi_ok):
        raise ValueError(
            f"payload_range must be (lo, hi) with {lo_ok:g} <= lo <= hi <= {hi_ok:g}, got {value!r}"
        )
    return lo, hi
