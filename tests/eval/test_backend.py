"""Backends: results in task order on local processes; the Ray path against a local Ray
instance started here (skipped without Ray: pip install "truckgym[ray]")."""

from __future__ import annotations

import csv
import subprocess
import sys

import pytest

from truckgym.eval.backend import check_backend, run_tasks


def test_local_backends_return_results_in_task_order():
    tasks = [3, -1, 4, -1, -5, 9]
    assert run_tasks(abs, tasks, jobs=1) == [3, 1, 4, 1, 5, 9]
    assert run_tasks(abs, tasks, jobs=2) == [3, 1, 4, 1, 5, 9]
    assert run_tasks(abs, tasks[:2], jobs=2, fresh_process=True) == [3, 1]
    assert run_tasks(abs, [], jobs=2) == []


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (("dask", 1, None), "backend"),
        (("local", 0, None), "jobs"),
        (("local", 1.5, None), "jobs"),
        (("local", 2, "auto"), "address"),
        (("ray", 2, " "), "address"),
    ],
)
def test_bad_backend_settings_name_the_argument(args, name):
    with pytest.raises(ValueError, match=name):
        check_backend(*args)


@pytest.mark.slow
def test_ray_backend_on_a_local_instance(tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    # Ray starts its workers at nice 15 (RayConfig worker_niceness): beside the other test
    # workers they got about 4 % of a core, and this one-cell run took 250-340 s, not 10
    monkeypatch.setenv("RAY_worker_niceness", "0")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        # this process is connected: the backend reuses the instance
        assert run_tasks(abs, [-2, 3, -4], backend="ray") == [2, 3, 4]
        address = ray.get_runtime_context().gcs_address
        # a separate driver reaches the instance through --address (the cluster path)
        out = tmp_path / "ray"
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "truckgym.eval.slope_table",
                "--backend",
                "ray",
                "--address",
                address,
                "--slopes",
                "6",
                "--speeds",
                "100",
                "--out",
                str(out),
                "-q",
            ],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
    finally:
        ray.shutdown()
    with open(out / "slope_table.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1 and rows[0]["outcome"] in ("completed", "failed")
    assert "Ray at" in (out / "report.md").read_text()
