"""The keyword arguments every environment takes besides its road's, validated: :class:`EnvOptions`.

:class:`~truckgym.envs.truck_env.TruckEnv` and the environments of
:mod:`~truckgym.envs.downhill` take these as keywords (``gymnasium.make`` passes them through);
the scenario's (road, initial state) are :class:`~truckgym.envs.scenario.ScenarioParams`. This is
the one home of their defaults. Every error names the argument and its allowed values.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from truckgym.envs.observation import OBSERVATIONS
from truckgym.envs.reward import RewardWeights
from truckgym.envs.scenario import tire_model as check_tire_model
from truckgym.envs.spec import ACTION_MODES
from truckgym.envs.validation import rates, scalar_in_range
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ
from truckgym.envs.vehicle_draw import VehicleDraw

DEFAULT_CONTROL_HZ = 10.0  # [Hz]
#: the environments' render modes (Gymnasium's ``metadata["render_modes"]``)
RENDER_MODES = ("human", "rgb_array")


def stop_option(value) -> float | str | None:
    """The ``emergency_stop_at`` argument checked: None, ``"bottom"`` or a station [m] >= 0."""
    if value is None or value == "bottom":
        return value
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (math.isfinite(value) and 0.0 <= value <= 1e5)
    ):
        raise ValueError(
            f"emergency_stop_at must be None, 'bottom' or a station in [0, 1e5] m, got {value!r}"
        )
    return float(value)


@dataclass(frozen=True, kw_only=True, eq=False)
class EnvOptions:
    """An environment's options as given (the table "Arguments" of
    :class:`~truckgym.envs.truck_env.TruckEnv`), checked at construction, with what they resolve
    to: ``control_hz`` and ``physics_hz`` as floats, ``observation`` the observation set
    (``None`` resolved: ``"descent"`` with ``action_mode="descent"``, else ``"standard"``),
    ``n_sub`` physics steps per control step, ``weights`` the :class:`RewardWeights`,
    ``stop_at`` / ``stop_speed`` the emergency stop's station [m] (or ``"bottom"``) and JTG
    design speed [km/h], ``stop_probability`` the share of episodes that run it (None: every
    episode; given, ``emergency_stop_at`` None means ``"bottom"``), ``vehicles`` the
    :class:`~truckgym.envs.vehicle_draw.VehicleDraw`."""

    tire_model: str = "lugre"
    control_hz: float = DEFAULT_CONTROL_HZ  # [Hz]
    physics_hz: float = DEFAULT_PHYSICS_HZ  # [Hz]
    action_mode: str = "pedal"
    observation: str | None = None  # None: "descent" with that action mode, else "standard"
    reward_weights: RewardWeights | Mapping[str, float] | None = None
    render_mode: str | None = None
    vehicle: str | VehicleConfig = DEFAULT_VEHICLE
    payload: float | None = None  # [-] fraction of the rated payload
    vehicle_choices: tuple[str | VehicleConfig, ...] | None = None
    payload_range: tuple[float, float] | None = None  # [-]
    anti_lock: bool = False
    emergency_stop_at: float | str | None = None  # [m] or "bottom"
    emergency_stop_design_speed: float | None = None  # [km/h]
    emergency_stop_probability: float | None = None  # [-] share of episodes with the stop
    # resolved (not arguments)
    n_sub: int = field(init=False)
    weights: RewardWeights = field(init=False)
    stop_at: float | str | None = field(init=False)
    stop_speed: float | None = field(init=False)
    stop_probability: float | None = field(init=False)
    vehicles: VehicleDraw = field(init=False)

    @classmethod
    def of(cls, owner: str, kwargs: Mapping) -> EnvOptions:
        """The options of the keyword arguments ``kwargs`` of environment ``owner`` (a class
        name, for the message naming any argument that is not an option)."""
        unknown = [k for k in kwargs if k not in _ARGUMENTS]
        if unknown:
            raise ValueError(f"unknown argument(s) {sorted(unknown)} for {owner}")
        return cls(**kwargs)

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        if not isinstance(self.anti_lock, bool):
            raise ValueError(f"anti_lock must be True or False, got {self.anti_lock!r}")
        share = self.emergency_stop_probability
        if share is not None:
            share = scalar_in_range("emergency_stop_probability", share, 0.0, 1.0)
        put("stop_probability", share)
        at = self.emergency_stop_at
        put("stop_at", stop_option("bottom" if at is None and share is not None else at))
        # [km/h] the JTG class the stop is judged by (None: the road's design speed)
        speed = self.emergency_stop_design_speed
        put(
            "stop_speed",
            None
            if speed is None
            else scalar_in_range("emergency_stop_design_speed", speed, 20.0, 120.0),
        )
        check_tire_model("tire_model", self.tire_model)
        control_hz, physics_hz, n_sub = rates(self.control_hz, self.physics_hz)
        put("control_hz", control_hz)
        put("physics_hz", physics_hz)
        put("n_sub", n_sub)
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}")
        if self.observation is None:
            put("observation", "descent" if self.action_mode == "descent" else "standard")
        elif self.observation not in OBSERVATIONS:
            raise ValueError(
                f"observation must be None or one of {OBSERVATIONS}, got {self.observation!r}"
            )
        if self.render_mode is not None and self.render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {list(RENDER_MODES)}, got {self.render_mode!r}"
            )
        put("weights", RewardWeights.coerce(self.reward_weights))
        put(
            "vehicles",
            VehicleDraw(self.vehicle, self.payload, self.vehicle_choices, self.payload_range),
        )


#: the keyword arguments of :class:`EnvOptions`
_ARGUMENTS = frozenset(f.name for f in dataclasses.fields(EnvOptions) if f.init)

__all__ = ["DEFAULT_CONTROL_HZ", "RENDER_MODES", "EnvOptions", "stop_option"]
