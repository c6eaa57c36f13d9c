"""Evaluator: slope-speed tables and learnt limits against JTG D20 (``docs/eval.md``).

* :mod:`~truckgym.eval.slope_table` - ``truckgym slope-table``: the constant-speed slope x speed
  sweep, the seed paper's Tables 2 and 4 beside JTG D20's Table 3;
* :mod:`~truckgym.eval.paper` - ``truckgym paper``: :mod:`~truckgym.eval.comfort` (section 5.1),
  :mod:`~truckgym.eval.safety` (section 6), :mod:`~truckgym.eval.model_check` (Table 1);
* :mod:`~truckgym.eval.learnt_limits` - ``truckgym learnt-limits``: the speed a policy settles
  at per slope, against JTG and the sweep;
* helpers: :mod:`~truckgym.eval.sweep` (validated settings), :mod:`~truckgym.eval.tables` (the
  reference data and the derivation rule), :mod:`~truckgym.eval.runs` (constant-speed runs of
  the env with per-physics-step records), :mod:`~truckgym.eval.backend` (local processes or
  Ray), :mod:`~truckgym.eval.report` (Markdown, CSV, figures).
"""
