"""tensile.Simulation: robot runs bit-identical to `tensile sim`, step by step, errors,
pickling, the GIL released and parallel determinism."""

from __future__ import annotations

import json
import multiprocessing
import pickle
import threading
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import tensile
from conftest import ROOT, read_csv, run_cli, same_bits


def cli_run(cli, sim: tensile.Simulation, out: Path, duration: float, record=True):
    """`tensile sim` with the simulation's own equivalent command line; (summary, trace, manifest)."""
    run_cli(cli, *sim.command_line(duration, record)[1:], "-o", str(out), "-q")
    summary = json.loads((out / "summary.json").read_text())
    columns, rows = read_csv(out / "trace.csv")
    manifest = json.loads((out / "manifest.json").read_text())
    return summary, (columns, rows), manifest


def assert_same_run(py: tensile.Outcome, cli_out):
    summary, (columns, rows), manifest = cli_out
    assert py.summary == summary
    assert py.trace.columns == columns
    assert same_bits(py.trace.values, rows)
    # The git revision is the build's (the extension's and the binary's may be built apart);
    # only the CLI writes a folder, so only its manifest lists the files written.
    strip = lambda m: {k: v for k, v in m.items() if k not in ("command_line", "git_revision", "outputs")}
    assert strip(py.manifest) == strip(manifest)
    assert py.manifest["git_revision"] == tensile.GIT_REVISION
    # The binary's argv: its path, then the Python run's own line, then `-o DIR -q`.
    assert py.manifest["command_line"][1:] == manifest["command_line"][1:-3]


CASES = {
    "reactive on flat": (dict(), 2.0, True),
    "overrides, random terrain, monitor": (
        dict(terrain="random:3", params={"reactive.w": 6, "strings.k": 900.0}, defines={"hx": 0, "hz": 1}, seed=5),
        1.5,
        ["reactive.w", "reactive.d"],
    ),
    "hopf cpg": (dict(controller="cdn/controllers/hopf_cpg.cdn", terrain="slope:8"), 1.0, True),
    "passive robot": (dict(passive=True, terrain="bumps"), 1.0, True),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bit_identical_to_tensile_sim(cli, tmp_path: Path, case):
    kwargs, duration, record = CASES[case]
    sim = tensile.Simulation(**kwargs)
    out = sim.run(duration, record=record)
    assert out.ok, out.failure
    assert_same_run(out, cli_run(cli, sim, tmp_path, duration, record))


def test_scenario_bit_identical_to_tensile_sim(cli, tmp_path: Path):
    sim = tensile.Simulation.from_scenario("cdn/scenarios/reactive-bumps.toml", duration=1.0)
    assert sim.spec["terrain"] is not None and sim.duration == 1.0
    out = sim.run()
    assert sim.command_line()[:3] == ["tensile", "sim", "cdn/scenarios/reactive-bumps.toml"]
    assert_same_run(out, cli_run(cli, sim, tmp_path, 1.0))


def test_runs_repeat_exactly_over_one_compiled_controller():
    sim = tensile.Simulation(params={"reactive.w": 8})
    a, b = sim.run(1.0), sim.run(1.0)
    assert a.summary == b.summary and a.trace == b.trace
    c = sim.run(1.0, record=False)
    assert c.summary == a.summary and len(c.trace) == 0


def test_result_fields():
    out = tensile.Simulation().run(1.0, record=["reactive.w"])
    assert len(out.trace) == 61 and out.trace.columns[0] == "time"
    assert {"com.x", "string0.tension", "robot.strings.target[0,0]", "reactive.w"} <= set(out.trace.columns)
    assert out.summary["duration"] == pytest.approx(1.0)
    assert set(out.summary) >= {"distance", "mean_speed", "heading_error_deg", "motor_energy_j", "pp_share"}
    assert out.manifest["seed"] == 1 and out.manifest["files"][0]["role"] == "model"
    assert out.manifest["command_line"][:2] == ["tensile", "sim"]
    assert out.ok and out.check() is out


def test_step_by_step_equals_one_run():
    sim = tensile.Simulation()
    whole = sim.run(1.0)
    assert sim.dt == pytest.approx(1 / 60)
    xs = []
    for _ in range(60):
        sim.step()
        xs.append(sim.value("com.x"))
    assert sim.time == pytest.approx(1.0)
    assert sim.value("reactive.w") == 15
    stepped = sim.finish()
    assert stepped.summary == whole.summary and stepped.trace == whole.trace
    assert xs == list(whole.trace["com.x"][1:])
    assert stepped.manifest["duration"] == pytest.approx(1.0)
    with pytest.raises(KeyError):
        sim.value("no.such.variable")


def test_set_value_changes_the_run():
    sim = tensile.Simulation()
    sim.step(30)
    sim.set_value("reactive.w", 2.0)
    assert sim.value("reactive.w") == 2.0
    sim.step(30)
    changed = sim.finish()
    assert changed.summary != tensile.Simulation().run(1.0).summary
    with pytest.raises(KeyError):
        sim.set_value("reactive.nothing", 1.0)


def test_binding_error_is_raised_with_its_location():
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.Simulation("tests/ui_bind/unknown_port.cdn")
    err = e.value
    assert (err.code, err.file, err.line, err.column) == ("E601", "tests/ui_bind/unknown_port.cdn", 2, 44)
    assert err.rendered == (ROOT / "tests/ui_bind/unknown_port.stderr").read_text()


def test_scenario_error_is_raised_with_its_location():
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.Simulation.from_scenario("tests/ui_scenario/bad_duration.toml")
    assert e.value.code.startswith("E7") and e.value.file.endswith("bad_duration.toml") and e.value.line
    assert e.value.rendered == (ROOT / "tests/ui_scenario/bad_duration.stderr").read_text()


def test_bad_values_are_diagnostics():
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.Simulation(duration=-1)
    assert e.value.code == "E710" and e.value.file is None
    with pytest.raises(tensile.DiagnosticError):
        tensile.Simulation(terrain="moon")
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.Simulation(monitor=["no_such_node.*"])
    assert e.value.code == "E712"
    with pytest.raises(ValueError):
        tensile.Simulation("cdn/controllers/reactive.cdn", passive=True)


def test_a_failing_run_returns_its_failure(tmp_path: Path):
    f = tmp_path / "diverges.cdn"
    f.write_text('include "robot.cdn"\nnode "blow" {\n  y = 1\n  y\' = "y * y * 100"\n}\n')
    with pytest.warns(tensile.DiagnosticWarning, match="W601"):
        sim = tensile.Simulation(f)
    assert any("W601" in w for w in sim.warnings)
    out = sim.run(2.0)
    assert not out.ok and out.failure.code == "E401" and 0 < out.failure.time < 2.0
    assert out.failure.line == 4
    assert 0 < len(out.trace) < 121
    with pytest.raises(tensile.DiagnosticError):
        out.check()
    back = pickle.loads(pickle.dumps(out))
    assert back.failure.code == "E401" and back.failure.time == out.failure.time and back.trace == out.trace
    with pytest.raises(tensile.DiagnosticError) as e:
        sim.step(200)
    assert e.value.code == "E401"


def test_pickle_simulation_outcome_and_error():
    sim = tensile.Simulation(terrain="random:2", params={"reactive.w": 9}, seed=4)
    again = pickle.loads(pickle.dumps(sim))
    a, b = sim.run(0.5), again.run(0.5)
    assert a.summary == b.summary and a.trace == b.trace and a.manifest == b.manifest
    c = pickle.loads(pickle.dumps(a))
    assert c.summary == a.summary and c.trace == a.trace and c.manifest == a.manifest
    scen = pickle.loads(pickle.dumps(tensile.Simulation.from_scenario("cdn/scenarios/reactive-flat.toml", duration=0.5)))
    assert scen.spec["scenario"].endswith("reactive-flat.toml")
    try:
        tensile.load("tests/ui/resolve_unknown_name.cdn")
    except tensile.DiagnosticError as err:
        e2 = pickle.loads(pickle.dumps(err))
        assert (e2.code, e2.file, e2.line, e2.column, e2.rendered) == (err.code, err.file, err.line, err.column, err.rendered)


def test_the_gil_is_released_while_simulating():
    sim = tensile.Simulation()
    t0 = time.perf_counter()
    sim.run(3.0, record=False)
    alone = time.perf_counter() - t0
    ticks = 0
    worker = threading.Thread(target=sim.run, args=(3.0,), kwargs={"record": False})
    worker.start()
    while worker.is_alive():
        ticks += 1
    worker.join()
    # Holding the GIL for the run would let the loop above tick a handful of times at most.
    assert ticks > 1000, f"{ticks} ticks in a {alone:.2f} s run"


def test_threads_give_the_serial_numbers():
    specs = [dict(terrain=f"random:{k}", params={"reactive.w": 6 + k}) for k in range(4)]
    serial = [tensile.Simulation(**s).run(1.0).summary for s in specs]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda s: tensile.Simulation(**s).run(1.0).summary, specs))
    assert threaded == serial


def _distance(sim: tensile.Simulation) -> tuple:
    out = sim.run(1.0)
    return out.summary["distance"], out.trace.values


def test_processes_give_the_serial_numbers():
    sims = [tensile.Simulation(terrain=f"random:{k}", params={"reactive.γ": -0.1 * k}) for k in range(1, 4)]
    serial = [_distance(s) for s in sims]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        parallel = list(pool.map(_distance, sims))
    for (d1, v1), (d2, v2) in zip(serial, parallel):
        assert d1 == d2 and same_bits(v1, v2)
