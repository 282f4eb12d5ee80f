"""The cost of calling tensile from Python against the same calls in Rust.

Times each case of ``python/bench/overhead.rs`` (the Rust side, through ``tensile::session``
directly) through the Python package, as the fastest of repeated calls (the least disturbed
by other work on the machine; both sides run ``--rounds`` times, alternating, and the best
round counts), and prints both and the difference. Run from the repository root after ``pip install ./python``:

    cargo build --release -p tensile-python --example overhead
    python python/bench/overhead.py [--rust target/release/examples/overhead] [--quick]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Dict

import tensile


def best_us(n: int, f: Callable[[], object]) -> float:
    f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t0) * 1e6)
    return min(ts)


def python_side(reps: int) -> Dict[str, float]:
    out: Dict[str, float] = {}
    net = tensile.load("cdn/examples/hopf.cdn")
    mon = ["oscillator.x", "oscillator.r"]
    out["network hopf 10 steps"] = best_us(reps * 10, lambda: net.run(t=(0, 0.01, 0.1), monitor=mon))
    out["network hopf 1000 steps"] = best_us(reps * 10, lambda: net.run(t=(0, 0.01, 10), monitor=mon))
    out["sim construct (load, compile, bind)"] = best_us(reps, lambda: tensile.Simulation())
    sim = tensile.Simulation()
    for case, d, rec in [
        ("sim run 0.1 s, trace", 0.1, True),
        ("sim run 1 s, trace", 1.0, True),
        ("sim run 1 s, no trace", 1.0, False),
        ("sim run 10 s, trace", 10.0, True),
    ]:
        out[case] = best_us(min(reps, 7) if d > 5 else reps, lambda: sim.run(d, record=rec))
    sim.start()
    out["step (one 1/60 s step)"] = best_us(reps * 20, sim.step)
    out["value(com.x)"] = best_us(reps * 100, lambda: sim.value("com.x"))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rust", default="target/release/examples/overhead", help="the Rust side's binary")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    reps = 5 if a.quick else 21
    rust: Dict[str, float] = {}
    py: Dict[str, float] = {}
    for _ in range(a.rounds):
        out = subprocess.run([a.rust] + (["--quick"] if a.quick else []), capture_output=True, text=True, check=True)
        for r in map(json.loads, out.stdout.splitlines()):
            rust[r["case"]] = min(rust.get(r["case"], float("inf")), r["us"])
        for case, us in python_side(reps).items():
            py[case] = min(py.get(case, float("inf")), us)
    print(f"| case | Rust | Python | Python - Rust | Python / Rust |")
    print(f"|---|---:|---:|---:|---:|")
    for case, r in rust.items():
        p = py[case]
        print(f"| {case} | {fmt(r)} | {fmt(p)} | {fmt(p - r)} | {p / r:.2f}x |")
    return 0


def fmt(us: float) -> str:
    if abs(us) >= 1e4:
        return f"{us / 1e3:.1f} ms"
    if abs(us) >= 1e3:
        return f"{us / 1e3:.2f} ms"
    return f"{us:.1f} µs"


if __name__ == "__main__":
    sys.exit(main())
