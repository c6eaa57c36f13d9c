"""Ride comfort (ISO 2631-1) and safety metrics.

* :mod:`truckgym.envs.metrics.iso2631` - batch :func:`~truckgym.envs.metrics.iso2631.evaluate`
  and the online :class:`~truckgym.envs.metrics.iso2631.ComfortMeter` (with a running window of
  the caller's chunks, the environments' 1 s value); the frequency weightings Wk, Wd, Wc, We
  (analog and digital) are :mod:`~truckgym.envs.metrics.weighting`;
* :mod:`truckgym.envs.metrics.safety` - load transfer, kinematics, tire-force and brake
  statistics, :func:`~truckgym.envs.metrics.safety.summarize` and
  :class:`~truckgym.envs.metrics.safety.SafetyAccumulator` (parts:
  :mod:`~truckgym.envs.metrics.dynamics`, :mod:`~truckgym.envs.metrics.safety_results`,
  :mod:`~truckgym.envs.metrics.accumulator`);
* :mod:`truckgym.envs.metrics.bench`, :mod:`truckgym.envs.metrics.plots` - command-line tools.

numpy/scipy only; parameters live in ``assets/metrics``. See ``docs/metrics.md``.
"""
