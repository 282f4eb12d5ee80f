"""The Ray examples on a local Ray with 2 CPUs: their results equal a serial loop's."""

from __future__ import annotations

import sys

import pytest

from conftest import ROOT

ray = pytest.importorskip("ray")
EXAMPLES = ROOT / "python" / "examples"
sys.path.insert(0, str(EXAMPLES))
import ray_optimize  # noqa: E402
import ray_sweep  # noqa: E402


@pytest.fixture(scope="module")
def local_ray():
    # Imported here as modules (not run as scripts, whose functions Ray ships by value), the
    # examples must be importable on the workers too.
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"PYTHONPATH": str(EXAMPLES)}},
    )
    yield
    ray.shutdown()


def test_sweep_equals_the_serial_loop(local_ray):
    points = ray_sweep.grid(gains=(6.0, 15.0), offsets=(-0.2, -0.4), terrain="random:3")
    on_ray = ray_sweep.sweep(points, 2.0)
    serial = ray_sweep.serial(points, 2.0)
    drop = lambda rs: [{k: v for k, v in r.items() if k != "wall_s"} for r in rs]
    assert drop(on_ray) == drop(serial)
    assert [r["params"] for r in on_ray] == [p["params"] for p in points]
    assert all(r["ok"] for r in on_ray) and len({r["distance"] for r in on_ray}) == 4


def test_optimize_equals_the_serial_loop(local_ray):
    best, history = ray_optimize.optimize(2, 1.0, ray_optimize.ray_evaluate, popsize=4, log=None)
    best_s, history_s = ray_optimize.optimize(2, 1.0, ray_optimize.serial_evaluate, popsize=4, log=None)
    assert history == history_s and best == best_s
    assert len(history) == 8 and best["distance"] == max(r["distance"] for r in history)
