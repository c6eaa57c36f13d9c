"""Simulation layers of truckgym and the Gymnasium environments built on them.

Each sub-package (``tires``, ``roads``, ``metrics``, ``vehicle``) is a library with no Gymnasium
inside. The flat modules here make the environments: ``truck_env`` (the base class),
``downhill`` (the environments),
``scenario``, ``observation`` (with ``descent_ahead``, the remaining descent it previews),
``reward``, ``episode``, ``render``, ``registration`` (the ids registered on ``import
truckgym``, ``-v0`` and ``-v1``), ``bench`` and ``record`` (command-line tools).
"""
