"""tensile from Python: Codyn-style ``.cdn`` networks and the tensegrity robot they control.

Two entry points, both on tensile's library API (the same numbers as the ``tensile`` command):

- :func:`load` a network and :meth:`Network.run` it over a time range (as ``tensile run``):
  the columns come back as numpy arrays in a :class:`Trace`.
- :class:`Simulation` (or :meth:`Simulation.from_scenario`) a robot run (as ``tensile sim``):
  :meth:`Simulation.run` gives an :class:`Outcome` with ``summary`` (dict), ``trace``
  (:class:`Trace`) and ``manifest`` (dict); :meth:`Simulation.step` and
  :meth:`Simulation.value` run it step by step.

Errors raise :class:`DiagnosticError` (code, message, file, line, column, rendered text).
The GIL is released while anything simulates, so threads run in parallel. Networks,
simulations, traces, outcomes and errors pickle (for multiprocessing and Ray): a network or
simulation pickles as the arguments it was made with and loads again where it is unpickled.

>>> import tensile
>>> sim = tensile.Simulation(terrain="slope:8", params={"reactive.w": 6})
>>> out = sim.run(10.0)
>>> round(out.summary["distance"], 2), out.trace["com.x"][-1]  # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
import warnings as _warnings
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import json

import numpy as np

from . import _tensile
from ._errors import DiagnosticError, DiagnosticWarning

__all__ = [
    "DiagnosticError",
    "DiagnosticWarning",
    "Network",
    "Outcome",
    "Simulation",
    "Trace",
    "load",
    "__version__",
]

try:
    from importlib.metadata import version as _version

    __version__ = _version("tensile")
except Exception:  # pragma: no cover - not installed as a distribution
    __version__ = "0.0.0"

#: The git revision the extension was built from (``-dirty`` with uncommitted changes).
GIT_REVISION: str = _tensile.GIT_REVISION

PathLike = Union[str, "os.PathLike[str]"]


def _num(v: Any) -> str:
    """A value as the command line would take it (floats in shortest round-trip form)."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _pairs(d: Optional[Mapping[str, Any]]) -> List[Tuple[str, str]]:
    return [(str(k), _num(v)) for k, v in (d or {}).items()]


def _warn(ws: Sequence[Tuple[str, str]], stacklevel: int = 3) -> None:
    for _code, text in ws:
        _warnings.warn(text.rstrip("\n"), DiagnosticWarning, stacklevel=stacklevel)


class Trace:
    """Recorded rows under named columns (``time`` first), as numpy arrays.

    ``trace["com.x"]`` is one column (a 1-D float64 array), ``trace.columns`` the names,
    ``trace.values`` the whole table as a 2-D array (rows x columns), ``len(trace)`` the
    number of rows; ``trace.to_pandas()`` a DataFrame (when pandas is installed).
    """

    __slots__ = ("columns", "values")

    def __init__(self, columns: Sequence[str], values: np.ndarray):
        self.columns: List[str] = list(columns)
        values = np.asarray(values, dtype=np.float64)
        if values.ndim != 2 or values.shape[1] != len(self.columns):
            raise ValueError(f"values of shape {values.shape} do not fit {len(self.columns)} columns")
        self.values: np.ndarray = values

    @classmethod
    def _from_native(cls, columns: Sequence[str], by_column: np.ndarray) -> "Trace":
        # The extension hands (columns, rows); its transpose is a column-contiguous view.
        return cls(columns, by_column.T)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(name) from None

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return self.values.shape[0]

    def __iter__(self) -> Iterator[str]:
        return iter(self.columns)

    def keys(self) -> List[str]:
        """The column names."""
        return list(self.columns)

    def items(self) -> Iterator[Tuple[str, np.ndarray]]:
        """``(name, column)`` pairs."""
        return ((c, self.values[:, i]) for i, c in enumerate(self.columns))

    @property
    def time(self) -> np.ndarray:
        """The ``time`` column."""
        return self["time"]

    def to_dict(self) -> Dict[str, np.ndarray]:
        """The columns as a dict of arrays."""
        return dict(self.items())

    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame (needs pandas; tensile does not depend on it)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Trace.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self.values, columns=self.columns)

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self.values if dtype is None else self.values.astype(dtype)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trace):
            return NotImplemented
        return self.columns == other.columns and np.array_equal(self.values, other.values, equal_nan=True)

    def __getstate__(self) -> Tuple[List[str], np.ndarray]:
        return (self.columns, self.values)

    def __setstate__(self, state: Tuple[List[str], np.ndarray]) -> None:
        self.columns, self.values = state

    def __repr__(self) -> str:
        shown = ", ".join(self.columns[:4]) + (", ..." if len(self.columns) > 4 else "")
        return f"Trace({len(self)} rows x {len(self.columns)} columns: {shown})"


def _range(t: Union[str, float, Sequence[float]]) -> str:
    if isinstance(t, str):
        return t
    if isinstance(t, (int, float)):
        return repr(float(t))
    parts = list(t)
    if not 1 <= len(parts) <= 3:
        raise ValueError(f"t must be to, (from, to) or (from, step, to), got {t!r}")
    return ":".join(repr(float(x)) for x in parts)


class Network:
    """A loaded and compiled ``.cdn`` network (see :func:`load`)."""

    def __init__(
        self,
        path: PathLike,
        defines: Optional[Mapping[str, Any]] = None,
        params: Optional[Mapping[str, Any]] = None,
        limits: Optional[Mapping[str, int]] = None,
    ):
        self.path = os.fspath(path)
        self._defines = dict(defines or {})
        self._params = dict(params or {})
        self._limits = dict(limits or {})
        self._net = _tensile.Network(
            self.path,
            _pairs(self._defines),
            [f"{k}={v}" for k, v in _pairs(self._params)],
            [f"{k}={v}" for k, v in self._limits.items()],
        )
        _warn(self._net.warnings)

    def run(
        self,
        t: Union[str, float, Sequence[float]] = (0.0, 0.001, 1.0),
        monitor: Sequence[str] = (),
        integrator: Optional[str] = None,
        seed: int = 1,
    ) -> Trace:
        """Integrates from ``from`` to ``to`` by ``step`` and returns the rows (one at
        ``from``, one after each step; ``time`` first), as ``tensile run -t from:step:to``.

        ``t``: ``to``, ``(from, to)``, ``(from, step, to)`` or the command line's
        ``"from:step:to"`` (default step 0.001, as Codyn). ``monitor``: selectors
        (``"h1.x"``, ``'"h{1:5}".x'``, ``"h*.x"``, ``"*"``; default: the ``| out``
        variables, else the states). ``integrator``: ``"rk4"`` or ``"euler"`` (default: the
        file's, else RK4). ``seed``: of ``rand()``. A run that diverges raises
        :class:`DiagnosticError` (E401) whose ``trace`` holds the rows before it.
        """
        columns, by_column, error = self._net.run(_range(t), list(monitor), integrator, int(seed))
        trace = Trace._from_native(columns, by_column)
        if error is not None:
            error.trace = trace
            raise error
        return trace

    @property
    def variables(self) -> List[str]:
        """Every variable's path."""
        return self._net.variables

    @property
    def states(self) -> List[str]:
        """The state variables' paths."""
        return self._net.states

    @property
    def default_monitor(self) -> List[str]:
        """What :meth:`run` records when ``monitor`` is empty."""
        return self._net.default_monitor

    @property
    def defines(self) -> Dict[str, str]:
        """The resolved defines."""
        return dict(self._net.defines)

    def __getstate__(self) -> Dict[str, Any]:
        return {"path": self.path, "defines": self._defines, "params": self._params, "limits": self._limits}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(state["path"], state["defines"], state["params"], state.get("limits"))  # type: ignore[misc]

    def __repr__(self) -> str:
        return f"tensile.Network({self.path!r}, {len(self.variables)} variables)"


def load(
    path: PathLike,
    defines: Optional[Mapping[str, Any]] = None,
    params: Optional[Mapping[str, Any]] = None,
    limits: Optional[Mapping[str, int]] = None,
) -> Network:
    """Loads and compiles the network in ``path`` (``-D`` ``defines`` and ``-p``
    ``node.var=value`` ``params`` overrides, as ``tensile run``; ``limits`` the loading
    budgets, as ``--limit NAME=VALUE``: ``{"expr_nodes": 10**7}``); raises
    :class:`DiagnosticError` when it does not load or compile."""
    return Network(path, defines, params, limits)


class Outcome:
    """A finished robot run.

    ``summary``: the figures of ``summary.json`` (distance, path_length, mean_speed,
    heading_error_deg (None when the robot did not move), motor_energy_j, com_start, com_end,
    contact_faces, contact_kinds, pp_transitions, transitions_from_planar, pp_share,
    duration). ``trace``: the rows of ``trace.csv`` (empty with ``record=False``).
    ``manifest``: ``manifest.json`` (versions, input files with sha256, defines, params,
    terrain, seed, time steps, the equivalent ``tensile sim`` command line).
    ``failure``: None, or the :class:`DiagnosticError` that stopped the run early (with
    ``time``; the trace and summary then cover the run up to it). ``ok``: no failure.
    """

    def __init__(
        self,
        summary: Dict[str, Any],
        trace: Trace,
        manifest: Dict[str, Any],
        failure: Optional[DiagnosticError] = None,
        warnings: Sequence[str] = (),
    ):
        self.summary = summary
        self.trace = trace
        self.manifest = manifest
        self.failure = failure
        self.warnings = list(warnings)

    @property
    def ok(self) -> bool:
        """Whether the run reached its duration."""
        return self.failure is None

    def check(self) -> "Outcome":
        """Raises the failure, if any; returns the outcome."""
        if self.failure is not None:
            raise self.failure
        return self

    @classmethod
    def _from_native(cls, native: Tuple[Any, ...], warnings: Sequence[str] = ()) -> "Outcome":
        columns, by_column, summary, manifest, failure = native
        return cls(json.loads(summary), Trace._from_native(columns, by_column), json.loads(manifest), failure, warnings)

    def __repr__(self) -> str:
        s = self.summary
        state = "ok" if self.ok else f"failed at t = {getattr(self.failure, 'time', math.nan):.3f} s"
        return f"Outcome({s.get('duration', 0):.2f} s, {s.get('distance', 0):.3f} m, {state})"


_SIM_ARGS = ("controller", "model", "terrain", "params", "defines", "seed", "monitor", "duration", "passive", "scenario")


class Simulation:
    """A robot run, as ``tensile sim``: a controller network (``controller``: a ``.cdn``
    file; None: the shipped ``cdn/controllers/reactive.cdn``; ``passive=True``: none, the
    robot alone), the robot and world ``model`` (None: the shipped
    ``models/icosahedron.toml``), ``terrain`` (``flat``, ``slope:DEG``, ``bumps``,
    ``random:SEED``, joined by ``+``; None: the model's), ``params`` (``-p``: model keys such
    as ``strings.k`` or controller variables such as ``reactive.w``), ``defines`` (``-D``),
    ``seed`` (of the random terrain and the controller's ``rand()``), ``monitor`` (``-m``:
    controller variables recorded beyond the commands) and the default ``duration`` (s, 60).

    Shipped files (``cdn/...``, ``models/...``) are found from any folder; other paths are
    taken relative to the current folder. Loading, compiling and binding happen here (errors
    raise :class:`DiagnosticError`), once: every :meth:`run` reuses the compiled controller.
    A simulation pickles as its arguments (not its step-by-step state).
    """

    def __init__(
        self,
        controller: Optional[PathLike] = None,
        model: Optional[PathLike] = None,
        terrain: Optional[str] = "flat",
        params: Optional[Mapping[str, Any]] = None,
        defines: Optional[Mapping[str, Any]] = None,
        seed: Optional[int] = 1,
        monitor: Sequence[str] = (),
        duration: Optional[float] = None,
        passive: bool = False,
        scenario: Optional[PathLike] = None,
    ):
        self._args: Dict[str, Any] = {
            "controller": None if controller is None else os.fspath(controller),
            "model": None if model is None else os.fspath(model),
            "terrain": terrain,
            "params": dict(params or {}),
            "defines": dict(defines or {}),
            "seed": seed,
            "monitor": list(monitor),
            "duration": None if duration is None else float(duration),
            "passive": bool(passive),
            "scenario": None if scenario is None else os.fspath(scenario),
        }
        a = self._args
        if a["passive"] and a["controller"] is not None:
            raise ValueError("passive=True runs no controller: give a controller or passive=True, not both")
        if a["scenario"] is not None and a["controller"] is not None:
            raise ValueError("a scenario names its controller: use Simulation.from_scenario(path) without one")
        self._sim = _tensile.Sim(
            controller=a["controller"],
            scenario=a["scenario"],
            passive=a["passive"],
            model=a["model"],
            terrain=a["terrain"],
            seed=a["seed"],
            duration=a["duration"],
            defines=_pairs(a["defines"]),
            params=[f"{k}={v}" for k, v in _pairs(a["params"])],
            monitor=a["monitor"],
        )
        self._warnings = [text.rstrip("\n") for _, text in self._sim.warnings]
        _warn(self._sim.warnings)
        self._stepper: Any = None

    @classmethod
    def from_scenario(
        cls,
        path: PathLike,
        *,
        model: Optional[PathLike] = None,
        terrain: Optional[str] = None,
        params: Optional[Mapping[str, Any]] = None,
        defines: Optional[Mapping[str, Any]] = None,
        seed: Optional[int] = None,
        monitor: Sequence[str] = (),
        duration: Optional[float] = None,
        passive: bool = False,
    ) -> "Simulation":
        """The run of a scenario file (``cdn/scenarios/NAME.toml``: controller, model,
        terrain, duration, defines, params, monitor); the values given here win over the
        file's, as options do on ``tensile sim SCENARIO.toml``."""
        return cls(
            model=model,
            terrain=terrain,
            params=params,
            defines=defines,
            seed=seed,
            monitor=monitor,
            duration=duration,
            passive=passive,
            scenario=path,
        )

    # -- one call --------------------------------------------------------------------------

    def run(self, duration: Optional[float] = None, record: Union[bool, Sequence[str]] = True) -> Outcome:
        """Runs from t = 0 for ``duration`` s (None: the simulation's, 60 by default) and
        returns the :class:`Outcome`. ``record``: True keeps the standard trace columns
        (time, centre of mass, payload, strings, nodes, the controller's commands and the
        ``monitor`` selection), a list of selectors adds those controller variables, False
        keeps no trace (the summary is measured either way; cheaper for sweeps).
        Each call is a fresh run: the same arguments give the same numbers."""
        keep, extra = self._record(record)
        d = None if duration is None else float(duration)
        native = self._sim.run(d, keep, extra, self._command_line(d, extra))
        return Outcome._from_native(native, self._warnings)

    @staticmethod
    def _record(record: Union[bool, Sequence[str]]) -> Tuple[bool, List[str]]:
        if isinstance(record, bool):
            return record, []
        if isinstance(record, str):
            return True, [record]
        return True, list(record)

    # -- step by step ----------------------------------------------------------------------

    def start(self, record: Union[bool, Sequence[str]] = True) -> "Simulation":
        """Starts (or restarts) the step-by-step run at t = 0 with this ``record`` (see
        :meth:`run`); :meth:`step` starts one with the defaults when none is running."""
        keep, extra = self._record(record)
        self._stepper = self._sim.start(keep, extra)
        self._stepper_monitor = extra
        return self

    def _live(self) -> Any:
        if self._stepper is None:
            self.start()
        return self._stepper

    def step(self, n: int = 1) -> None:
        """Takes ``n`` controller steps (of :attr:`dt` s; the GIL released). A failure
        raises :class:`DiagnosticError` (with ``time``); :meth:`finish` still gives the
        outcome up to it."""
        failure = self._live().step(int(n))
        if failure is not None:
            raise failure

    def run_for(self, seconds: float) -> None:
        """Steps for ``seconds`` of simulated time (rounded to whole steps)."""
        self.step(int(round(seconds / self.dt)))

    def value(self, name: str) -> float:
        """The current value of a controller variable (``reactive.w``; a matrix element is
        ``path[r,c]``) or of a plant output column (``com.x``, ``string3.tension``); raises
        KeyError when there is none of that name."""
        v = self._live().value(name)
        if v is None:
            raise KeyError(name)
        return v

    def set_value(self, name: str, value: float) -> None:
        """Sets a controller variable between steps (a host write, see the Rust
        ``Session::set_value``); raises KeyError when there is none of that name."""
        if not self._live().set_value(name, float(value)):
            raise KeyError(name)

    @property
    def time(self) -> float:
        """Simulated time of the step-by-step run, s."""
        return self._live().time

    @property
    def dt(self) -> float:
        """The controller step, s."""
        return self._live().dt

    def finish(self) -> Outcome:
        """Ends the step-by-step run and returns its :class:`Outcome` (the next
        :meth:`step` starts a new run at t = 0)."""
        stepper, self._stepper = self._live(), None
        t = stepper.time
        native = stepper.finish(self._command_line(t, getattr(self, "_stepper_monitor", [])))
        return Outcome._from_native(native, self._warnings)

    # -- description -----------------------------------------------------------------------

    @property
    def spec(self) -> Dict[str, Any]:
        """What runs, resolved (controller, model, terrain, seed, duration, defines, params,
        monitor, scenario)."""
        return self._sim.spec

    @property
    def duration(self) -> float:
        """The default duration of :meth:`run`, s."""
        return self._sim.duration

    @property
    def warnings(self) -> List[str]:
        """The load's warnings (also issued as :class:`DiagnosticWarning`)."""
        return list(self._warnings)

    def command_line(self, duration: Optional[float] = None, record: Union[bool, Sequence[str]] = True) -> List[str]:
        """The ``tensile sim`` command line of the same run (what the manifest records)."""
        return self._command_line(duration, self._record(record)[1])

    def _command_line(self, duration: Optional[float], extra: Sequence[str]) -> List[str]:
        a = self._args
        cmd = ["tensile", "sim"]
        if a["scenario"] is not None:
            cmd.append(a["scenario"])
        elif a["controller"] is not None:
            cmd.append(a["controller"])
        if a["passive"]:
            cmd.append("--passive")
        if a["model"] is not None:
            cmd += ["--model", a["model"]]
        if a["terrain"] is not None:
            cmd += ["--terrain", a["terrain"]]
        d = duration if duration is not None else a["duration"]
        if d is not None:
            cmd += ["--duration", repr(float(d))]
        if a["seed"] is not None:
            cmd += ["--seed", str(a["seed"])]
        for k, v in _pairs(a["defines"]):
            cmd += ["-D", f"{k}={v}"]
        for k, v in _pairs(a["params"]):
            cmd += ["-p", f"{k}={v}"]
        for m in list(a["monitor"]) + list(extra):
            cmd += ["-m", m]
        return cmd

    def __getstate__(self) -> Dict[str, Any]:
        return dict(self._args)

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(**state)  # type: ignore[misc]

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._args.items() if v not in (None, {}, [], False))
        return f"tensile.Simulation({args})"
