"""A grid of reactive-controller runs as Ray tasks.

Sweeps the reactive controller's gain ``reactive.w`` and offset ``reactive.γ`` (section 6.3 of
the thesis, ``cdn/controllers/reactive.cdn``) over a terrain, one Ray task per run, and
prints the distance each rolled. The same script runs on this machine and on a cluster:

    python python/examples/ray_sweep.py                     # a local Ray with 2 CPUs
    python python/examples/ray_sweep.py --address auto      # the cluster of `ray start`
    RAY_ADDRESS=ray://head:10001 python python/examples/ray_sweep.py
    ray job submit --working-dir . -- python python/examples/ray_sweep.py

Every task builds its own :class:`tensile.Simulation` from plain arguments, so the tasks
carry a few bytes and each worker loads the (shipped, embedded) controller itself; tensile is
imported on the workers only, so with ``--wheel`` the driver needs nothing but Ray. A run's
numbers depend only on its arguments, never on the worker or the order, so the sweep equals
a serial loop over the same grid (``python/tests/test_ray.py`` checks it).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

#: The grid: every combination of these values.
GAINS = (5.0, 10.0, 15.0)
OFFSETS = (-0.2, -0.3, -0.4)


def grid(gains: Sequence[float] = GAINS, offsets: Sequence[float] = OFFSETS, terrain: str = "flat") -> List[Dict[str, Any]]:
    """The runs of the sweep, as plain dicts (what a task receives)."""
    return [
        {"terrain": terrain, "params": {"reactive.w": w, "reactive.γ": g}} for w, g in itertools.product(gains, offsets)
    ]


def evaluate(point: Dict[str, Any], duration: float) -> Dict[str, Any]:
    """One run: the point with its figures (no trace is kept, only the summary)."""
    import tensile  # on the worker: the driver needs only Ray (see connect's `wheel`)

    t0 = time.perf_counter()
    sim = tensile.Simulation(terrain=point["terrain"], params=point["params"], seed=point.get("seed", 1))
    out = sim.run(duration, record=False)
    s = out.summary
    return {
        **point,
        "ok": out.ok,
        "distance": s["distance"],
        "mean_speed": s["mean_speed"],
        "heading_error_deg": s["heading_error_deg"],
        "motor_energy_j": s["motor_energy_j"],
        "pp_share": s["pp_share"],
        "wall_s": time.perf_counter() - t0,
    }


def connect(address: Optional[str] = None, cpus: int = 2, wheel: Optional[str] = None, working_dir: Optional[str] = None) -> None:
    """Starts a local Ray with ``cpus`` CPUs, or joins the cluster at ``address`` (or at
    ``$RAY_ADDRESS``). On a cluster whose nodes lack the package, ``wheel`` ships a built
    tensile wheel to every worker (``runtime_env`` ``py_modules``); ``working_dir`` ships a
    folder of your own ``.cdn`` and model files (the shipped ones need nothing)."""
    import ray

    if ray.is_initialized():
        return
    env: Dict[str, Any] = {}
    if wheel:
        env["py_modules"] = [os.path.abspath(wheel)]
    if working_dir:
        env["working_dir"] = working_dir
    kwargs: Dict[str, Any] = {"runtime_env": env} if env else {}
    if address or os.environ.get("RAY_ADDRESS"):
        ray.init(address=address, **kwargs)
    else:
        ray.init(num_cpus=cpus, **kwargs)


def sweep(points: Sequence[Dict[str, Any]], duration: float) -> List[Dict[str, Any]]:
    """Every point as one Ray task; the results in the points' order."""
    import ray

    task = ray.remote(num_cpus=1)(evaluate)
    return ray.get([task.remote(p, duration) for p in points])


def serial(points: Sequence[Dict[str, Any]], duration: float) -> List[Dict[str, Any]]:
    """The same runs in a plain loop, in this process."""
    return [evaluate(p, duration) for p in points]


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--address", help="a Ray cluster to join (`auto`, `ray://HOST:10001`); default: $RAY_ADDRESS, else a local Ray")
    ap.add_argument("--cpus", type=int, default=2, help="CPUs of the local Ray (default 2)")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run (default 10)")
    ap.add_argument("--terrain", default="flat", help="terrain of every run (default flat)")
    ap.add_argument("--wheel", help="a tensile wheel to install on the workers (runtime_env py_modules)")
    ap.add_argument("--working-dir", help="a folder to ship to the workers (runtime_env working_dir)")
    ap.add_argument("--out", help="also write one JSON line per run to this file")
    a = ap.parse_args(argv)

    connect(a.address, a.cpus, a.wheel, a.working_dir)
    points = grid(terrain=a.terrain)
    t0 = time.perf_counter()
    results = sweep(points, a.duration)
    wall = time.perf_counter() - t0
    print(f"{'w':>6} {'γ':>6} {'distance m':>11} {'speed m/s':>10} {'energy J':>9}")
    for r in results:
        p = r["params"]
        print(f"{p['reactive.w']:6.1f} {p['reactive.γ']:6.2f} {r['distance']:11.3f} {r['mean_speed']:10.3f} {r['motor_energy_j']:9.0f}")
    best = max(results, key=lambda r: r["distance"])
    print(f"{len(results)} runs of {a.duration:g} s in {wall:.2f} s; best {best['params']}: {best['distance']:.3f} m")
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            for r in results:
                f.write(json.dumps(r, ensure_ascii=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
