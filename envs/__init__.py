"""Simulation layers of truckgym and the Gymnasium environments built on them.

Each sub-package (``tires``, ``roads``, ``metrics``, ``vehicle``) is a library with no Gymnasium
inside. The flat modules here make the environments: ``truck_env`` (the base class),
``downhill`` (the environments),
``scenario``, ``observation``, ``reward``, ``episode``, ``render``, ``registration`` (the ids
registered on ``import truckgym``), ``bench`` and ``record`` (command-line tools).
"""
