"""Register the truckgym environments with Gymnasium (called on ``import truckgym``).

String entry points keep ``import truckgym`` light: nothing of PyBullet or the simulation is
imported until ``gymnasium.make`` builds an environment. The time limits are in control steps
at the default 10 Hz (``max_episode_steps`` of ``gymnasium.make`` overrides them, e.g. for
another ``control_hz``).
"""

from __future__ import annotations

#: id -> (entry point, max_episode_steps). LongDownhill: the 3.7 km paper road in 600 s is a
#: mean of 22 km/h; RandomHighway: 5 km in 750 s, 24 km/h. Slower policies are truncated. Both
#: leave room below the slowest speed the reward ranks best (about 30 km/h on an ISO class-C
#: road, docs/envs.md "Rewards"), so the limit does not bind a policy that drives well.
ENVIRONMENTS: dict[str, tuple[str, int]] = {
    "truckgym/LongDownhill-v0": ("truckgym.envs.downhill:LongDownhillEnv", 6000),
    "truckgym/RandomHighway-v0": ("truckgym.envs.downhill:RandomHighwayEnv", 7500),
}


def register_envs() -> None:
    """Register every id of :data:`ENVIRONMENTS` that is not registered yet (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, (entry_point, steps) in ENVIRONMENTS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps)


__all__ = ["ENVIRONMENTS", "register_envs"]
