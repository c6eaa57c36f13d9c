"""Test configuration: slow tests run with --runslow (CI always passes it).

At the end of a run the terminal summary reports the peak resident memory of every test
process (the main one and each pytest-xdist worker) and the tests that grew it most: PyBullet
never frees a terrain mesh, so a process's peak is at least what all its tests left behind.
"""

from __future__ import annotations

import os
import pickle
import resource
import sys

import pytest
from _pytest.reports import TestReport
from _pytest.runner import runtestprotocol

from truckgym._system import rss_mb

#: tests listed in the summary as leaving the most resident memory behind
_TOP_GROWTH = 8


def _peak_rss_mb(who=resource.RUSAGE_SELF) -> float:
    """Peak resident set size of this process [MB] (ru_maxrss: KiB on Linux, bytes on macOS);
    with ``RUSAGE_CHILDREN`` that of its largest finished child (a test's subprocess)."""
    peak = resource.getrusage(who).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10


def pytest_addoption(parser):
    parser.addoption(
        "--runslow", action="store_true", default=False, help="also run tests marked slow"
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def _run_forked(item, nextitem) -> list[TestReport]:
    """``item``'s set-up, call and teardown reports, run in a forked child: what the test leaves
    in memory (PyBullet's terrain meshes) goes when the child ends."""
    config = item.config
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run the protocol, send the reports, leave without clean-up
        os.close(read)
        status = 0
        try:
            reports = runtestprotocol(item, log=False, nextitem=nextitem)
            data = [
                config.hook.pytest_report_to_serializable(config=config, report=r) for r in reports
            ]
            with os.fdopen(write, "wb") as fh:
                pickle.dump(data, fh)
        except BaseException:  # whatever it is, the parent reports the failure
            status = 1
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(status)
    os.close(write)
    with os.fdopen(read, "rb") as fh:
        payload = fh.read()
    _, wait_status = os.waitpid(pid, 0)
    if payload:
        return [
            config.hook.pytest_report_from_serializable(config=config, data=d)
            for d in pickle.loads(payload)
        ]
    reason = f"the forked child of this test ended with wait status {wait_status}, no report"
    return [TestReport(item.nodeid, item.location, {}, "failed", reason, "call")]


class _Isolated:
    """Tests marked ``isolated`` run in a forked child (see :func:`_run_forked`)."""

    @pytest.hookimpl(tryfirst=True)
    def pytest_runtest_protocol(self, item, nextitem):
        if item.get_closest_marker("isolated") is None or not hasattr(os, "fork"):
            return None
        item.ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
        for report in _run_forked(item, nextitem):
            item.ihook.pytest_runtest_logreport(report=report)
        # this process's own fixtures (set up for earlier tests) end where the next test
        # no longer needs them, as after any test
        item.session._setupstate.teardown_exact(nextitem)
        item.ihook.pytest_runtest_logfinish(nodeid=item.nodeid, location=item.location)
        return True


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    before = rss_mb()  # what a test leaves behind: PyBullet's meshes stay until the process ends
    yield
    grown = rss_mb() - before
    if grown > 1.0:
        item.config._rss_growth = [*getattr(item.config, "_rss_growth", []), (grown, item.nodeid)]


def _plain(value):
    """``value`` with numpy scalars and arrays turned into Python numbers and lists, so that
    pytest-xdist can send a test's ``record_property`` figures to the main process."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_plain(v) for v in value)
    if hasattr(value, "tolist"):  # numpy scalar or array
        return value.tolist()
    return value


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    report.user_properties = [(name, _plain(v)) for name, v in report.user_properties]


def pytest_sessionfinish(session):
    config = session.config
    growth = sorted(getattr(config, "_rss_growth", []), reverse=True)[:_TOP_GROWTH]
    if hasattr(config, "workeroutput"):  # a pytest-xdist worker: hand the figures to the main
        config.workeroutput["peak_rss_mb"] = _peak_rss_mb()
        config.workeroutput["child_rss_mb"] = _peak_rss_mb(resource.RUSAGE_CHILDREN)
        config.workeroutput["rss_growth"] = growth


#: one short episode of each compiled tire model: every numba kernel of the env step compiles
#: (or loads from numba's on-disk cache) in this one process
_WARM_UP = """
import gymnasium as gym
import numpy as np
import truckgym
for tire_model in ("lugre", "lugre_lumped", "magic_formula"):
    env = gym.make("truckgym/LongDownhill-v0", action_mode="pedal", tire_model=tire_model)
    env.reset(seed=0)
    for _ in range(2):
        env.step(np.array([0.1, 0.0], dtype=np.float32))
    env.close()
"""


def _warm_numba_cache(config) -> None:
    """Before pytest-xdist starts its workers, compile the kernels once into numba's cache
    (``cache=True``): on a fresh clone every worker compiled them at once, and its first
    test took 120 s on 2 cores. A child process, so that this one stays without PyBullet."""
    import subprocess

    n = getattr(config.option, "numprocesses", None)
    if hasattr(config, "workerinput") or not n or n in (0, 1):
        return
    # a failure here is left to the tests, which report it where it belongs
    subprocess.run([sys.executable, "-c", _WARM_UP], check=False, capture_output=True)


def pytest_configure(config):
    _warm_numba_cache(config)
    config.pluginmanager.register(_Isolated(), "truckgym-isolated")
    config._rss_peaks = {}
    config._rss_growth_all = []
    if config.pluginmanager.hasplugin("xdist"):
        config.pluginmanager.register(_XdistRss(config), "truckgym-xdist-rss")


class _XdistRss:
    """Collects the workers' peak RSS as they finish (pytest-xdist's ``pytest_testnodedown``)."""

    def __init__(self, config):
        self.config = config

    def pytest_testnodedown(self, node, error):
        out = getattr(node, "workeroutput", {})
        if "peak_rss_mb" in out:
            self.config._rss_peaks[node.gateway.id] = out["peak_rss_mb"]
            self.config._rss_peaks[f"{node.gateway.id}'s children"] = out["child_rss_mb"]
            self.config._rss_growth_all.extend(tuple(g) for g in out.get("rss_growth", []))


def pytest_terminal_summary(terminalreporter, config):
    if hasattr(config, "workeroutput"):
        return
    peaks = {
        "main": _peak_rss_mb(),
        "main's children": _peak_rss_mb(resource.RUSAGE_CHILDREN),
        **config._rss_peaks,
    }
    growth = sorted([*getattr(config, "_rss_growth", []), *config._rss_growth_all], reverse=True)[
        :_TOP_GROWTH
    ]
    tr = terminalreporter
    tr.section("peak RSS of the test processes")
    tr.write_line(", ".join(f"{name} {mb:.0f} MB" for name, mb in peaks.items()))
    tr.write_line("left behind by a test (its process's resident memory after it minus before):")
    for mb, nodeid in growth:
        tr.write_line(f"  +{mb:6.0f} MB  {nodeid}")
