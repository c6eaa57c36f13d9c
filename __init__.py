"""truckgym: heavy-truck downhill speed policy, LuGre tires, procedural roads, ISO 2631 comfort.

The layers are libraries that can be used and tested on their own:

- :mod:`truckgym.envs.tires` -- LuGre (distributed, lumped, steady state) and Magic Formula tire
  models and the stiff wheel-spin integrator (numpy only);
- :mod:`truckgym.assets` -- parameter files with units and sources, URDFs.

Later layers (roads, metrics, vehicle, Gymnasium environments, agents, evaluator) build on them.
Importing the package registers the Gymnasium environments ``truckgym/LongDownhill-v0`` and
``truckgym/RandomHighway-v0`` (string entry points: PyBullet is imported only by
``gymnasium.make``).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("truckgym")
except PackageNotFoundError:  # pragma: no cover - running from a tree that is not installed
    __version__ = "0.0.0"

from truckgym.envs.registration import register_envs

register_envs()

__all__ = ["__version__"]
