"""Register the truckgym environments with Gymnasium (called on ``import truckgym``).

String entry points keep ``import truckgym`` light: nothing of PyBullet or the simulation is
imported until ``gymnasium.make`` builds an environment. The time limits are in control steps
at the default 10 Hz (``max_episode_steps`` of ``gymnasium.make`` overrides them, e.g. for
another ``control_hz``).

Gymnasium's versioning rule: a change of the defaults is a new version and the old id keeps its
behaviour. The ``-v1`` ids are the same classes as the ``-v0`` ids with the defaults of
:data:`V1_DEFAULTS` (the long-descent driver's action and observation on the exhaust-brake
rigid truck); ``gymnasium.make`` arguments override them as usual.
"""

from __future__ import annotations

import copy

#: id -> (entry point, max_episode_steps) of the first versions. LongDownhill: the 3.7 km
#: paper road in 600 s is a mean of 22 km/h; RandomHighway: 5 km in 750 s, 24 km/h. Slower
#: policies are truncated. Both leave room below the slowest speed the reward ranks best (about
#: 30 km/h on an ISO class-C road, docs/envs.md "Rewards"), so the limit does not bind a policy
#: that drives well.
ENVIRONMENTS: dict[str, tuple[str, int]] = {
    "truckgym/LongDownhill-v0": ("truckgym.envs.downhill:LongDownhillEnv", 6000),
    "truckgym/RandomHighway-v0": ("truckgym.envs.downhill:RandomHighwayEnv", 7500),
}


def _v1_reward_weights() -> dict[str, float]:
    """The reward weights the ``-v1`` ids change (``assets/envs/reward_v1.toml``)."""
    from truckgym.assets import load_toml

    return {k: float(e["value"]) for k, e in load_toml("envs/reward_v1.toml")["params"].items()}


#: the defaults the ``-v1`` ids register (keyword arguments of the env classes): the
#: long-descent driver's action and observation, the exhaust-brake truck, and a reward that
#: prices the GSRS brake limit (``reward_weights``: ``assets/envs/reward_v1.toml``)
V1_DEFAULTS: dict[str, object] = {
    "action_mode": "descent",
    "observation": "descent",
    "vehicle": "rigid_6x4_exhaust",
    "reward_weights": _v1_reward_weights(),
}

#: id -> (entry point, max_episode_steps, registered keyword arguments) of the later versions:
#: the same roads, so the same time limits as their ``-v0`` (a longer ``descent_length`` or
#: ``height_difference`` needs ``max_episode_steps``, as with ``-v0``)
VERSIONS: dict[str, tuple[str, int, dict]] = {
    env_id.replace("-v0", "-v1"): (entry_point, steps, V1_DEFAULTS)
    for env_id, (entry_point, steps) in ENVIRONMENTS.items()
}


def registered_ids() -> tuple[str, ...]:
    """Every id :func:`register_envs` registers, ``-v0`` first."""
    return (*ENVIRONMENTS, *VERSIONS)


def register_envs() -> None:
    """Register every id of :data:`ENVIRONMENTS` and :data:`VERSIONS` that is not registered
    yet (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, (entry_point, steps) in ENVIRONMENTS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps)
    for env_id, (entry_point, steps, kwargs) in VERSIONS.items():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point=entry_point,
                max_episode_steps=steps,
                kwargs=copy.deepcopy(kwargs),  # the env must not share the defaults' dicts
            )


__all__ = ["ENVIRONMENTS", "V1_DEFAULTS", "VERSIONS", "register_envs", "registered_ids"]
