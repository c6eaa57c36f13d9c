"""The truck: URDF, LuGre tires in PyBullet, driveline and brakes, driver."""
