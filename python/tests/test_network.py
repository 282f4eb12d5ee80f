"""tensile.load / Network.run: columns as numpy arrays, bit-identical to `tensile run`."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

import tensile
from conftest import ROOT, read_csv, run_cli, same_bits


def test_run_gives_numpy_columns():
    net = tensile.load("cdn/examples/hopf.cdn")
    tr = net.run(t=(0, 0.01, 10), monitor=["oscillator.x", "oscillator.r"])
    assert tr.columns == ["time", "oscillator.x", "oscillator.r"]
    assert len(tr) == 1001 and tr.values.shape == (1001, 3)
    x = tr["oscillator.x"]
    assert isinstance(x, np.ndarray) and x.dtype == np.float64
    assert tr.time[0] == 0 and tr.time[-1] == pytest.approx(10)
    # The README's first rows (`tensile run cdn/examples/hopf.cdn -t 0:0.01:10`).
    assert x[1] == -0.06279050995816522 and tr["oscillator.r"][1] == 0.9999999766493157
    assert "oscillator.r" in tr and list(tr) == tr.columns
    assert set(tr.to_dict()) == set(tr.columns)


@pytest.mark.parametrize(
    "example, t, monitor, extra",
    [
        ("cdn/examples/hopf.cdn", "0:0.01:10", ["oscillator.x", "oscillator.r"], {}),
        ("cdn/examples/phase_chain.cdn", "0:0.005:2", ["*"], {}),
        ("cdn/examples/vanderpol.cdn", "0:0.01:5", [], {"integrator": "euler", "seed": 7}),
        ("cdn/examples/bouncing_ball.cdn", "0:0.001:3", [], {}),
    ],
)
def test_bit_identical_to_tensile_run(cli, tmp_path: Path, example, t, monitor, extra):
    out = tmp_path / "run.csv"
    args = ["run", example, "-t", t, "-o", str(out)]
    for m in monitor:
        args += ["-m", m]
    if "integrator" in extra:
        args += ["--integrator", extra["integrator"]]
    if "seed" in extra:
        args += ["--seed", str(extra["seed"])]
    run_cli(cli, *args)
    columns, rows = read_csv(out)
    tr = tensile.load(example).run(t=t, monitor=monitor, **extra)
    assert tr.columns == columns
    assert same_bits(tr.values, rows)


def test_tuple_and_string_ranges_agree():
    net = tensile.load("cdn/examples/hopf.cdn")
    assert net.run(t=(0, 0.01, 1)) == net.run(t="0:0.01:1")
    assert len(net.run(t=1.0)) == 1001  # `to` alone: the default step 0.001
    with pytest.raises(ValueError, match="whole number of steps"):
        net.run(t=(0, 0.3, 1))


def test_defines_and_params_override():
    base = tensile.load("cdn/examples/hopf.cdn")
    fast = tensile.load("cdn/examples/hopf.cdn", params={"oscillator.target_frequency": 2})
    assert not same_bits(base.run(t=(0, 0.01, 1))["oscillator.x"], fast.run(t=(0, 0.01, 1))["oscillator.x"])
    assert "oscillator.x" in base.states and "oscillator.x" in base.variables


def test_load_error_carries_its_location():
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.load("tests/ui/resolve_unknown_name.cdn")
    err = e.value
    assert (err.code, err.file, err.line, err.column) == ("E220", "tests/ui/resolve_unknown_name.cdn", 4, 17)
    assert err.message == "unknown name `frequncy`"
    assert err.hint == "did you mean `frequency`?"
    # The rendered text is the command line's, byte for byte.
    assert err.rendered == (ROOT / "tests/ui/resolve_unknown_name.stderr").read_text()
    assert str(err).startswith("[E220] Error: unknown name `frequncy`")


def test_every_ui_diagnostic_renders_as_the_command_line_does():
    files = sorted((ROOT / "tests/ui").glob("*.cdn"))
    assert len(files) > 40
    for cdn in files:
        golden = cdn.with_suffix(".stderr").read_text()
        # A `## from:step:to` first line is the range the golden was made with.
        lines = cdn.read_text().splitlines()
        first = lines[0]
        t = first[3:].strip() if first.startswith("## ") else "0:0.01:0.1"
        # `# --limit NAME=VALUE` lines are the budgets the golden was made with.
        limits = dict(l.split("--limit", 1)[1].strip().split("=", 1) for l in lines if l.startswith("# --limit "))
        with pytest.raises(tensile.DiagnosticError) as e:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", tensile.DiagnosticWarning)
                tensile.load(cdn.relative_to(ROOT), limits=limits).run(t=t)
        assert e.value.rendered == golden, cdn.name


def test_missing_file():
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.load("no/such/file.cdn")
    assert e.value.code.startswith("E0")


def test_runtime_failure_keeps_the_rows_before_it(tmp_path: Path):
    f = tmp_path / "blowup.cdn"
    f.write_text('x = 1\nx\' = "x * x"\n')
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.load(f).run(t=(0, 0.01, 10))
    assert e.value.code == "E401"
    assert e.value.line == 2
    assert 0 < len(e.value.trace) < 1001


def test_pickle_network_and_trace():
    net = tensile.load("cdn/examples/hopf.cdn", defines={}, params={"oscillator.target_frequency": 2})
    tr = net.run(t=(0, 0.01, 1))
    net2 = pickle.loads(pickle.dumps(net))
    assert net2.run(t=(0, 0.01, 1)) == tr
    tr2 = pickle.loads(pickle.dumps(tr))
    assert tr2 == tr and same_bits(tr2.values, tr.values)


def test_to_pandas_when_installed():
    pd = pytest.importorskip("pandas")
    df = tensile.load("cdn/examples/hopf.cdn").run(t=(0, 0.01, 1)).to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns)[0] == "time"


def test_limits_are_the_command_lines_budgets():
    assert tensile.load("tests/ui/budget_statements.cdn").variables
    with pytest.raises(tensile.DiagnosticError) as e:
        tensile.load("tests/ui/budget_statements.cdn", limits={"statements": 2000})
    assert e.value.code == "E286"
    with pytest.raises(ValueError, match="unknown limit `nope`"):
        tensile.load("tests/ui/budget_statements.cdn", limits={"nope": 1})
