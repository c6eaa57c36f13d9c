"""The simulated world of a :class:`~truckgym.envs.truck_env.TruckEnv`: its PyBullet client, the
vehicle in it and the road under it.

:class:`EnvWorld` is a base of ``TruckEnv``: it opens the client (:meth:`EnvWorld._connect`)
and closes it (``close``; also when the env is collected, and ``__setstate__`` rebuilds an
unpickled env from its constructor arguments), puts an episode's vehicle in it (built once per
vehicle configuration, on a placeholder ground until a road is set) and loads an episode's road
with what the driver and the observation read of it (lookup tables, path follower, the longest
descent, the downhill stretches). The attributes it sets are the env's (``vehicle``, ``road``,
``_cid``, ...): the step and the reset read them.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from truckgym.envs import render
from truckgym.envs.descent_ahead import DescentAhead
from truckgym.envs.observation import RoadTables
from truckgym.envs.roads import Road
from truckgym.envs.scenario import descent_info
from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.driver import PathFollower, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.vehicle import Vehicle


class EnvWorld:
    """The client, the vehicle and the road of an environment (a base of ``TruckEnv``: it needs
    ``tire_model``, ``physics_hz``, ``_anti_lock``, ``_ep`` (the episode parameters),
    ``_needs_terrain``, ``_terrain`` and ``_resolve_stop``)."""

    def _connect(self, render_mode: str | None, default: VehicleConfig) -> None:
        """Open the PyBullet client for ``render_mode`` with the ``default`` vehicle in it (and
        the chase camera for ``"rgb_array"``); on an error the client is closed again."""
        self._cid = render.connect(render_mode)
        try:
            pb.setGravity(0.0, 0.0, -G, physicsClientId=self._cid)
            # built once per vehicle on a placeholder ground; each road is set with set_ground
            self.vehicle = None
            self._build_vehicle(default)
            self._camera = render.ChaseCamera(self._cid) if render_mode == "rgb_array" else None
        except Exception:
            pb.disconnect(physicsClientId=self._cid)
            self._cid = None  # __del__ must not disconnect a later client that reuses the id
            raise

    # ------------------------------------------------------------------ the client's life
    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        cid, self._cid = getattr(self, "_cid", None), None
        if cid is not None and pb.isConnected(physicsClientId=cid):
            pb.disconnect(physicsClientId=cid)

    def __setstate__(self, state: dict) -> None:
        # EzPickle: rebuild from the constructor arguments. The client moves to this object,
        # so the temporary one must not disconnect it when it is collected.
        out = type(self)(*state["_ezpickle_args"], **state["_ezpickle_kwargs"])
        self.__dict__.update(out.__dict__)
        out._cid = None

    def __del__(self):
        # at interpreter shutdown pybullet, and contextlib itself, may already be gone
        try:  # noqa: SIM105
            self.close()
        except Exception:
            pass

    @property
    def client_id(self) -> int | None:
        """The PyBullet client this environment owns (``None`` once closed)."""
        return self._cid

    # ------------------------------------------------------------------ vehicle
    def _build_vehicle(self, config: VehicleConfig) -> None:
        """Put ``config``'s truck in the client (replacing the last one) on the current road."""
        if self.vehicle is not None:
            if self.vehicle.config == config:
                return
            self.vehicle = None
            self._empty_client()
        vehicle = Vehicle(
            self._cid,
            PlaneGround(),
            tire_model=self.tire_model,
            dt=1.0 / self.physics_hz,
            config=config,
            anti_lock=self._anti_lock,
        )
        if getattr(self, "road", None) is not None:
            vehicle.set_ground(self.road)
        self.vehicle = vehicle
        self._tandem_x = vehicle.truck.p.tandem_x  # [m] follower reference, < 0
        self._wheelbase = -self._tandem_x  # [m] front axle to the tandem centre
        self._cruise = SpeedController(config.driver)
        self._brake_fail = vehicle.brakes.params.failure_temperature  # [C]
        self._vehicle_info = config.info()
        self._wheel_groups = config.wheel_groups

    def _empty_client(self) -> None:
        """Empty the client for a new vehicle: ``resetSimulation``, then gravity again.

        Removing the old truck is not enough. PyBullet caches a body's inverse-dynamics model
        (``calculateMassMatrix``, which the truck's suspension is assembled from) by the
        multibody's address, and ``removeBody`` leaves the entry. A new truck allocated at that
        address gets the old truck's mass matrix: measured, 13 of 40 rebuilds over two presets
        and payloads 0.5-1.3, off by up to 7e4 in the payload's entries, and an error when the
        sizes differ (bullet3 issue 4809). ``resetSimulation`` is the one call that clears the
        cache. A terrain mesh goes with it and is loaded again when needed
        (:meth:`_ensure_terrain`)."""
        pb.resetSimulation(physicsClientId=self._cid)
        pb.setGravity(0.0, 0.0, -G, physicsClientId=self._cid)
        self._terrain.mesh = self._terrain.key = None

    def _ensure_terrain(self) -> None:
        """Load the current road's terrain again if it is needed and went with a new vehicle."""
        if self._needs_terrain and self.road is not None and self._terrain.mesh is None:
            self._terrain.load(self.road, self._road_key)

    @property
    def vehicle_config(self) -> VehicleConfig:
        """The vehicle of the current episode."""
        return self.vehicle.config

    # ------------------------------------------------------------------ road
    def _load_road(self, spec, road_seed: int) -> None:
        """Build the road of ``spec`` with the random parts of ``road_seed`` and set it under the
        vehicle, with its tables, path follower, descent and emergency-stop station."""
        # drop the old road first, so its ~7 MB of tables are free before the new ones exist
        self.road = self._tables = self._follower = self._road_key = None
        road = Road.build(spec, np.random.default_rng(road_seed))
        ep = self._ep
        if road.length < ep.start_station + ep.end_margin + 1.0:
            raise ValueError(
                f"the road ({road.length:g} m) is too short for an episode: "
                f"it must exceed {ep.start_station + ep.end_margin + 1.0:g} m"
            )
        self._tables = RoadTables(road, spec.cross_section.lane_centre)
        self._follower = PathFollower(road)
        if self._needs_terrain:
            self._terrain.load(road, (spec, road_seed))
        self.vehicle.set_ground(road)
        self.road = road
        self._descent = descent_info(road)  # what a brake-aware controller plans with (GSRS)
        self._descent_ahead = DescentAhead(spec.vertical)  # the "descent" observation's preview
        self._stop_station = self._resolve_stop(road)
        self._lane_width = spec.cross_section.lane_width  # [m]
        self._road_key = (spec, road_seed)


__all__ = ["EnvWorld"]
