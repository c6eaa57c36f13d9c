"""Ride comfort (ISO 2631-1) and safety metrics.

* :mod:`truckgym.envs.metrics.iso2631` - frequency weightings Wk, Wd, Wc, We (analog and
  digital), batch :func:`~truckgym.envs.metrics.iso2631.evaluate` and the online
  :class:`~truckgym.envs.metrics.iso2631.ComfortMeter`;
* :mod:`truckgym.envs.metrics.safety` - load transfer, kinematics, tire-force and brake
  statistics, :func:`~truckgym.envs.metrics.safety.summarize` and
  :class:`~truckgym.envs.metrics.safety.SafetyAccumulator`;
* :mod:`truckgym.envs.metrics.bench`, :mod:`truckgym.envs.metrics.plots` - command-line tools.

numpy/scipy only; parameters live in ``assets/metrics``. See ``docs/metrics.md``.
"""
