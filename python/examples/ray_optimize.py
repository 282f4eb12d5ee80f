"""CMA-ES over the reactive controller's parameters, each generation evaluated as Ray tasks.

Maximises the distance the robot rolls in ``--duration`` s over ``reactive.w`` (reactivity),
``reactive.γ`` (the gain on the heading) and ``reactive.ℓ0`` (the inner strings' offset
rest length), searched in [0, 1]^3 and mapped onto the ranges in ``BOUNDS``. The optimiser
is pycma's ask/tell ``CMAEvolutionStrategy`` (seeded, so a run is repeatable); every
candidate of a generation is one Ray task, and the fitnesses come back in the candidates'
order. The same script runs on this machine and, unchanged, on a cluster:

    python python/examples/ray_optimize.py                  # a local Ray with 2 CPUs
    python python/examples/ray_optimize.py --address auto   # the cluster of `ray start`
    ray job submit --working-dir . -- python python/examples/ray_optimize.py --generations 30

It prints one line per generation and the best parameters found, and with ``--out`` writes
every evaluation as a JSON line.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # pycma warns when matplotlib is missing; it is not needed
    import cma

try:  # the connection helper is shared with the sweep (also when run as a script)
    from ray_sweep import connect
except ImportError:  # pragma: no cover - imported as python.examples.ray_optimize
    from .ray_sweep import connect  # type: ignore[no-redef]

#: The searched parameters and their ranges: x in [0, 1] maps to lo + x * (hi - lo).
BOUNDS: Dict[str, Tuple[float, float]] = {
    "reactive.w": (2.0, 30.0),
    "reactive.γ": (-0.8, 0.0),
    "reactive.ℓ0": (0.40, 0.50),
}


def params_of(x: Sequence[float]) -> Dict[str, float]:
    """The controller parameters of a point of [0, 1]^n."""
    return {k: lo + float(v) * (hi - lo) for (k, (lo, hi)), v in zip(BOUNDS.items(), x)}


def fitness(x: Sequence[float], duration: float, terrain: str = "flat") -> Dict[str, Any]:
    """One evaluation: minus the distance rolled (CMA-ES minimises), with the figures."""
    import tensile  # on the worker: the driver needs only Ray and pycma

    params = params_of(x)
    out = tensile.Simulation(terrain=terrain, params=params).run(duration, record=False)
    s = out.summary
    # A run that fails (the network diverges) gets the worst fitness but stays in the study.
    f = -s["distance"] if out.ok else 0.0
    return {"x": [float(v) for v in x], "params": params, "fitness": f, "distance": s["distance"], "ok": out.ok}


Evaluate = Callable[[List[List[float]], float, str], List[Dict[str, Any]]]


def ray_evaluate(xs: List[List[float]], duration: float, terrain: str) -> List[Dict[str, Any]]:
    """A generation as Ray tasks, results in the candidates' order."""
    import ray

    task = ray.remote(num_cpus=1)(fitness)
    return ray.get([task.remote(x, duration, terrain) for x in xs])


def serial_evaluate(xs: List[List[float]], duration: float, terrain: str) -> List[Dict[str, Any]]:
    """The same generation in a plain loop."""
    return [fitness(x, duration, terrain) for x in xs]


def optimize(
    generations: int,
    duration: float,
    evaluate: Evaluate = ray_evaluate,
    popsize: int = 8,
    seed: int = 1,
    terrain: str = "flat",
    log: Optional[Callable[[str], None]] = print,
) -> Tuple[Dict[str, Any], List[Dict[str, Any]]]:
    """Runs CMA-ES for ``generations``; the best evaluation and every evaluation."""
    es = cma.CMAEvolutionStrategy(
        [0.5] * len(BOUNDS), 0.25, {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed, "verbose": -9}
    )
    history: List[Dict[str, Any]] = []
    for g in range(generations):
        xs = [list(map(float, x)) for x in es.ask()]
        t0 = time.perf_counter()
        results = evaluate(xs, duration, terrain)
        es.tell(xs, [r["fitness"] for r in results])
        for r in results:
            r["generation"] = g
        history.extend(results)
        best = min(history, key=lambda r: r["fitness"])
        if log:
            log(
                f"generation {g:3d}: best of generation {-min(r['fitness'] for r in results):7.3f} m, "
                f"best so far {best['distance']:7.3f} m ({time.perf_counter() - t0:.2f} s)"
            )
    return min(history, key=lambda r: r["fitness"]), history


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--address", help="a Ray cluster to join (`auto`, `ray://HOST:10001`); default: $RAY_ADDRESS, else a local Ray")
    ap.add_argument("--cpus", type=int, default=2, help="CPUs of the local Ray (default 2)")
    ap.add_argument("--generations", type=int, default=6, help="CMA-ES generations (default 6)")
    ap.add_argument("--popsize", type=int, default=8, help="candidates per generation (default 8)")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per evaluation (default 10)")
    ap.add_argument("--terrain", default="flat", help="terrain of every evaluation (default flat)")
    ap.add_argument("--seed", type=int, default=1, help="seed of CMA-ES (default 1)")
    ap.add_argument("--wheel", help="a tensile wheel to install on the workers (runtime_env py_modules)")
    ap.add_argument("--working-dir", help="a folder to ship to the workers (runtime_env working_dir)")
    ap.add_argument("--out", help="also write one JSON line per evaluation to this file")
    a = ap.parse_args(argv)

    connect(a.address, a.cpus, a.wheel, a.working_dir)
    t0 = time.perf_counter()
    best, history = optimize(a.generations, a.duration, ray_evaluate, a.popsize, a.seed, a.terrain)
    print(f"{len(history)} evaluations of {a.duration:g} s in {time.perf_counter() - t0:.1f} s")
    print("best: " + ", ".join(f"{k} = {v:.4g}" for k, v in best["params"].items()) + f": {best['distance']:.3f} m")
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            for r in history:
                f.write(json.dumps(r, ensure_ascii=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
