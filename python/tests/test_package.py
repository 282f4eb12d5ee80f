"""The package itself: the stubs of the native module match it, the public names exist."""

from __future__ import annotations

import ast
from pathlib import Path

import tensile
from tensile import _tensile


def test_stubs_match_the_native_module():
    stub = ast.parse((Path(tensile.__file__).parent / "_tensile.pyi").read_text())
    classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    assert set(classes) == {n for n in dir(_tensile) if isinstance(getattr(_tensile, n), type)}
    for name, cls in classes.items():
        stubbed = {f.name for f in cls.body if isinstance(f, ast.FunctionDef) and f.name != "__init__"}
        native = {n for n in dir(getattr(_tensile, name)) if not n.startswith("_")}
        assert stubbed == native, name


def test_public_names():
    for name in tensile.__all__:
        assert hasattr(tensile, name), name
    assert (Path(tensile.__file__).parent / "py.typed").is_file()
    assert tensile.__version__ and tensile.GIT_REVISION


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    from conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    block = readme.split("## From Python", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    assert len(block.strip().splitlines()) == 5
    monkeypatch.chdir(tmp_path)  # from any folder: the shipped files are embedded
    exec(compile(block, "README.md", "exec"), {})
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].endswith(" m") and float(printed[0][:-2]) > 1.0
