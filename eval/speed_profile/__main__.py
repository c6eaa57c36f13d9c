"""``python -m truckgym.eval.speed_profile``: the ``truckgym speed-profile`` command."""

from truckgym.cli import module_main

if __name__ == "__main__":
    raise SystemExit(module_main("truckgym.eval.speed_profile"))
