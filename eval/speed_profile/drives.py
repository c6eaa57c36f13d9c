"""The drives along the road: one ``CustomRoadEnv`` run per :class:`DriveTask` (a controller,
or :class:`SignController` obeying the signs, optionally with an emergency stop), its trace on
the station grid, and the choice of the drive the limits build on."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from truckgym.eval.speed_profile.signs import Segment, signs_at

#: controller specs with a meaning here beyond make_controller's (none today: ``model`` is
#: make_controller's planner, ``gsrs`` the faithful GSRS weight-specific speed)
ALIASES: dict[str, str] = {}


@dataclass(frozen=True, kw_only=True)
class DriveTask:
    """One drive along the road (picklable for the process pool)."""

    spec: object  # RoadSpec
    controller: str  # spec string, or "signs"
    vehicle: str
    payload: float
    seed: int
    anti_lock: bool
    initial_speed: float  # [km/h]
    tire_model: str = "lugre"
    control_hz: float = 10.0
    signs: tuple = ()  # ((start [m], end [m], sign [km/h]), ...) for "signs"
    stop_at: float | None = None  # [m] emergency stop station
    stop_design_speed: float | None = None  # [km/h] its JTG class
    max_time: float = 3600.0  # [s] of simulated driving
    label: str = ""


class SignController:
    """Follows the signed limit at the front axle's station (``info["station"]``) in
    ``target_speed`` mode: the env's cruise controller holds it, slowing at its rate after a
    lower sign. ``segments``: :class:`Segment` s or ``(start, end, sign)`` tuples."""

    action_mode = "target_speed"

    def __init__(self, segments):
        segs = [
            s if isinstance(s, Segment) else Segment(float(s[0]), float(s[1]), float(s[2]), "")
            for s in segments
        ]
        if not segs:
            raise ValueError("segments must hold at least one signed segment")
        self.segments = segs
        self.name = "signs"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs, info) -> np.ndarray:
        from truckgym.envs.spec import target_action

        return target_action(signs_at(self.segments, float((info or {}).get("station", 0.0))))


def make_drive_controller(spec: str):
    """A controller for a drive: ``model`` (the planner, :class:`ModelRule`), or any spec of
    :func:`~truckgym.agents.controllers.make_controller`."""
    from truckgym.agents.controllers import make_controller

    return make_controller(ALIASES.get(spec, spec))


def drive(task: DriveTask) -> dict:
    """Drive the road once; the trace per control step and the outcome."""
    from truckgym.envs.downhill import CustomRoadEnv
    from truckgym.envs.observation import brake_names, feature_index, feature_slice
    from truckgym.envs.rollout import rollout

    t0, c0 = time.perf_counter(), time.process_time()
    ctrl = (
        SignController(task.signs)
        if task.controller == "signs"
        else make_drive_controller(task.controller)
    )
    v0 = task.initial_speed
    env = CustomRoadEnv(
        task.spec,
        action_mode=ctrl.action_mode,
        vehicle=task.vehicle,
        payload=task.payload,
        initial_speed_range=(v0, v0),
        tire_model=task.tire_model,
        control_hz=task.control_hz,
        anti_lock=task.anti_lock,
        emergency_stop_at=task.stop_at,
        emergency_stop_design_speed=task.stop_design_speed,
    )
    check = getattr(ctrl, "check_spaces", None)
    if check is not None:
        check(env.observation_space, env.action_space)
    i_v, i_ltr = feature_index("speed"), feature_index("ltr_axle_max")
    i_ay, i_aw = feature_index("accel_lat"), feature_index("comfort_a_w_1s")
    i_t = feature_slice(brake_names())
    rows: list[tuple] = []
    stop: dict = {}

    def on_step(obs, reward, terminated, truncated, info):
        if info.get("emergency_stop") is not None:
            stop.update(info["emergency_stop"])
            return False
        o = np.asarray(obs, dtype=float)
        rows.append(
            (
                float(info["station"]),
                float(o[i_v]),
                float(np.max(o[i_t])),
                float(o[i_ltr]),
                float(o[i_ay]),
                float(o[i_aw]),
            )
        )
        return False

    try:
        rec = rollout(
            env,
            ctrl,
            on_step=on_step,
            seed=task.seed,
            max_steps=math.ceil(task.max_time * task.control_hz),
        )
    finally:
        env.close()
    a = np.array(rows, dtype=float).reshape(-1, 6)
    m = rec.info["metrics"]
    return {
        "label": task.label,
        "controller": getattr(ctrl, "name", task.controller),
        "reason": rec.reason,
        "completed": rec.reason in ("end", "emergency_stop"),
        "station": a[:, 0],
        "speed": a[:, 1],
        "brake_temperature": a[:, 2],
        "ltr": a[:, 3],
        "accel_lat": a[:, 4],
        "a_w_1s": a[:, 5],
        "max_brake_temperature": float(m["max_brake_temperature"]),
        "max_ltr": float(m["max_ltr"]),
        "a_v": float(m["a_v"]),
        "end_station": float(rec.info["station"]),
        "stop": stop or None,
        "stop_at": task.stop_at,
        "sim_time": float(m["time"]),
        "wall_time": time.perf_counter() - t0,
        "cpu_time": time.process_time() - c0,
    }


def on_grid(trace: dict, key: str, stations) -> np.ndarray:
    """A drive's ``key`` at the grid ``stations`` [m] (largest value of the steps that end in
    each grid cell, linear in between; the first value before the drive's start)."""
    st = np.maximum.accumulate(np.asarray(trace["station"], dtype=float))
    val = np.asarray(trace[key], dtype=float)
    grid = np.asarray(stations, dtype=float)
    if st.size == 0:
        return np.zeros_like(grid)
    out = np.interp(grid, st, val, left=val[0], right=val[-1])
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0)


def _flaw(model, r: dict) -> str:
    """'' if the drive ``r`` is one a sign can build on, else why not."""
    if not r["completed"]:
        return f"did not complete the road ({r['reason']} at {r['end_station']:.0f} m)"
    if r["max_brake_temperature"] >= model.brake_limit:
        return (
            f"overheated its brakes ({r['max_brake_temperature']:.0f} C >= {model.brake_limit:g} C)"
        )
    if r["max_ltr"] >= model.ltr_limit:
        return f"lifted a wheel (|LTR| {r['max_ltr']:.2f})"
    return ""


def choose_drive(model, primary: dict, check: dict | None, controller: str, cross_check):
    """The drive the limits build on: the controller's ``primary`` if it drove the road to its
    end within the brake and stability limits of ``model``, else the cross-check's ``check``
    if that did. Returns ``(primary, check, choice)``, swapped where the cross-check is used,
    with ``choice`` saying which and why."""
    why = _flaw(model, primary)
    choice = (
        f"`{controller}` drove the road to its end within the brake and stability limits; "
        "its drive sets the drum state, seat vibration and load transfer the limits use"
    )
    if why:
        if check is not None and not _flaw(model, check):
            choice = (
                f"`{controller}` {why}, so the cross-check `{cross_check}` (which did "
                "not) sets the drive the limits use"
            )
            primary, check = check, primary
        else:
            choice = f"`{controller}` {why} and no other drive did better; the limits use it"
    return primary, check, choice
