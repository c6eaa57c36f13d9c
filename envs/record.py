"""Record an episode of a truckgym environment to an animated GIF (chase camera, headless).

The frames come from ``render_mode="rgb_array"`` (PyBullet's software renderer, no display
needed) and are written with Pillow, which matplotlib already depends on. Policies:

* ``cruise`` - ``action_mode="target_speed"`` with a constant ``--target-speed`` [km/h];
* ``coast`` - pedal mode, no throttle, no brake, retarder off;
* ``random`` - pedal mode, uniform random actions from the seeded action space.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np
from tqdm import tqdm

log = logging.getLogger(__name__)
POLICIES = ("cruise", "coast", "random")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default="truckgym/LongDownhill-v0", help="registered env id")
    parser.add_argument("--out", default="out/episode.gif", help="GIF file to write")
    parser.add_argument("--steps", type=int, default=600, help="control steps at most")
    parser.add_argument("--every", type=int, default=5, help="a frame every N control steps")
    parser.add_argument(
        "--speedup", type=float, default=4.0, help="playback speed relative to simulated time"
    )
    parser.add_argument("--policy", choices=POLICIES, default="cruise", help="who drives")
    parser.add_argument(
        "--target-speed", type=float, default=60.0, help="cruise policy: speed limit [km/h], 10-110"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the episode")


def run(
    env: str = "truckgym/LongDownhill-v0",
    out: str = "out/episode.gif",
    steps: int = 600,
    every: int = 5,
    speedup: float = 4.0,
    policy: str = "cruise",
    target_speed: float = 60.0,
    seed: int = 0,
) -> Path:
    """Drive one episode (at most ``steps`` control steps) and write every ``every``-th frame;
    returns the GIF's path."""
    import gymnasium as gym
    from PIL import Image

    import truckgym  # noqa: F401 - registers the ids
    from truckgym.envs.spec import TARGET_SPEED_RANGE, target_action

    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    for name, v in (("steps", steps), ("every", every)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    if not speedup > 0.0:
        raise ValueError(f"speedup must be > 0, got {speedup!r}")
    lo, hi = TARGET_SPEED_RANGE
    if not lo <= target_speed <= hi:
        raise ValueError(f"target_speed must be in [{lo:g}, {hi:g}] km/h, got {target_speed!r}")
    mode = "target_speed" if policy == "cruise" else "pedal"
    e = gym.make(env, render_mode="rgb_array", action_mode=mode)
    try:
        e.reset(seed=seed)
        e.action_space.seed(seed)
        frames = [e.render()]
        info: dict = {}
        for k in tqdm(range(1, steps + 1), desc="recording", disable=None):
            if policy == "cruise":
                a = target_action(target_speed)
            elif policy == "coast":
                a = np.array([0.0, -1.0], dtype=np.float32)
            else:
                a = e.action_space.sample()
            _, _, term, trunc, info = e.step(a)
            if k % every == 0 or term or trunc:
                frames.append(e.render())
            if term or trunc:
                break
        fps = e.unwrapped.control_hz
    finally:
        e.close()
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    duration = round(1000.0 * every / fps / speedup)  # [ms] per frame
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration, loop=0)
    log.info(
        "%d frames, %d control steps, end: %s -> %s",
        len(images),
        k,
        info.get("termination") or "not terminated",
        path,
    )
    return path


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
