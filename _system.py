"""Process measurements shared by the benchmarks and the long-run tests."""

from __future__ import annotations

import os


def rss_mb() -> float:
    """Resident set size of this process [MB] (NaN where /proc is missing)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:  # pragma: no cover - not Linux
        return float("nan")
