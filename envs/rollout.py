"""One episode of an environment driven by a controller: the one loop every caller shares.

:func:`rollout` is what the benchmark, the slope table, the learnt limits and the paper
experiments run: reset, then ``controller.act`` and ``env.step`` until the episode ends, with
two optional hooks, ``on_step`` at the control rate (it sees every step's result and may end
the run) and ``on_substep`` at the physics rate (the env's :attr:`TruckEnv.on_substep`: each
physics sub-step's :class:`~truckgym.envs.vehicle.vehicle.VehicleState`). It returns an
:class:`EpisodeRecord`.

It lives with the environments, not with the agents: it needs of a controller only the two
methods of :class:`~truckgym.agents.controllers.Controller` (``reset(seed)``,
``act(obs, info)``), so the envs stay at the bottom of the package's imports (agents and eval
import them, never the reverse) and a user of the env alone gets the loop without SB3.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: how a rollout can end besides the env's termination reasons (``info["termination"]``)
STOPS = ("time_limit", "timeout", "stopped")


@dataclass(frozen=True)
class EpisodeRecord:
    """What one :func:`rollout` gave (``info`` is the last step's, or the reset's if none ran).

    ``reason``: the env's termination reason (``info["termination"]``), ``"time_limit"`` if a
    ``TimeLimit`` wrapper truncated it, ``"timeout"`` after ``max_steps`` steps, ``"stopped"``
    if ``on_step`` ended it."""

    seed: int | None
    steps: int  # control steps taken
    episode_return: float  # sum of the rewards
    reason: str
    info: dict
    wall_time: float  # [s] reset included

    @property
    def metrics(self) -> dict:
        """The episode metrics (``info["metrics"]`` of the last step)."""
        return self.info["metrics"]

    @property
    def completed(self) -> bool:
        """True if the episode reached the road's end."""
        return self.reason == "end"


def rollout(
    env,
    controller,
    on_step: Callable | None = None,
    on_substep: Callable | None = None,
    *,
    seed: int | None = None,
    options: dict | None = None,
    max_steps: int | None = None,
    on_reset: Callable | None = None,
) -> EpisodeRecord:
    """Drive one episode of ``env`` (a truckgym env, wrapped or not) with ``controller``.

    ``env.reset(seed=seed, options=options)`` and ``controller.reset(seed)`` start it
    (``on_reset(obs, info)`` sees the reset's result); every action must lie in the env's
    action space (``ValueError`` naming the controller).
    ``on_step(obs, reward, terminated, truncated, info)`` runs after every step, the last
    included; a true result ends the run (``"stopped"``, unless the env ended it there).
    ``on_substep(state)`` is set as the env's physics-rate hook for the episode (and the hook
    before it is put back afterwards). ``max_steps`` caps the control steps (``"timeout"``)."""
    if max_steps is not None and (
        isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0
    ):
        raise ValueError(f"max_steps must be an integer >= 0 or None, got {max_steps!r}")
    base = env.unwrapped
    before = base.on_substep
    name = getattr(controller, "name", type(controller).__name__)
    space = env.action_space
    t0 = time.perf_counter()
    base.on_substep = on_substep
    try:
        obs, info = env.reset(seed=seed, options=options)
        if on_reset is not None:
            on_reset(obs, info)
        controller.reset(seed)
        steps, ret, reason = 0, 0.0, "timeout"
        while max_steps is None or steps < max_steps:
            action = controller.act(obs, info)
            if not space.contains(np.asarray(action, dtype=np.float32)):
                raise ValueError(
                    f"controller {name!r} gave action {action!r} outside the action space {space}"
                )
            obs, reward, terminated, truncated, info = env.step(action)
            ret += float(reward)
            steps += 1
            stop = on_step is not None and on_step(obs, reward, terminated, truncated, info)
            if terminated or truncated or stop:
                reason = (
                    info["termination"]
                    if terminated
                    else "time_limit"
                    if truncated
                    else ("stopped")
                )
                break
    finally:
        base.on_substep = before
    return EpisodeRecord(seed, steps, ret, reason, info, time.perf_counter() - t0)


__all__ = ["STOPS", "EpisodeRecord", "rollout"]
