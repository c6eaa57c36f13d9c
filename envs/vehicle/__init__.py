"""The vehicles: configurations as data (:class:`VehicleConfig`), the generated URDF, LuGre
tires in PyBullet, suspension, driveline and endurance brakes, drum brakes, driver."""

from truckgym.envs.vehicle.config import VehicleConfig

__all__ = ["VehicleConfig"]
