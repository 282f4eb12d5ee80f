"""Typed stubs of the native module ``tensile._tensile`` (the Rust half of the package).

The public API is ``tensile`` (``python/tensile/__init__.py``, typed inline); these classes
are what it wraps. Traces leave as ``(columns, array)`` with the array shaped
``(len(columns), rows)``.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._errors import DiagnosticError

_Path = Union[str, PathLike[str]]
_Native = Tuple[List[str], npt.NDArray[np.float64], str, str, Optional[DiagnosticError]]

GIT_REVISION: str
MAX_DURATION: float

class Network:
    def __init__(
        self,
        path: _Path,
        defines: List[Tuple[str, str]] = ...,
        params: List[str] = ...,
        limits: List[str] = ...,
    ) -> None: ...
    def run(
        self, range: str, monitor: List[str] = ..., integrator: Optional[str] = ..., seed: int = ...
    ) -> Tuple[List[str], npt.NDArray[np.float64], Optional[DiagnosticError]]: ...
    @property
    def variables(self) -> List[str]: ...
    @property
    def states(self) -> List[str]: ...
    @property
    def default_monitor(self) -> List[str]: ...
    @property
    def defines(self) -> List[Tuple[str, str]]: ...
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...

class Sim:
    def __init__(
        self,
        controller: Optional[_Path] = ...,
        scenario: Optional[_Path] = ...,
        passive: bool = ...,
        model: Optional[_Path] = ...,
        terrain: Optional[str] = ...,
        seed: Optional[int] = ...,
        duration: Optional[float] = ...,
        defines: List[Tuple[str, str]] = ...,
        params: List[str] = ...,
        monitor: List[str] = ...,
    ) -> None: ...
    def run(
        self,
        duration: Optional[float] = ...,
        record: bool = ...,
        monitor: List[str] = ...,
        command_line: List[str] = ...,
    ) -> _Native: ...
    def start(self, record: bool = ..., monitor: List[str] = ...) -> Stepper: ...
    @property
    def duration(self) -> float: ...
    @property
    def controller(self) -> Optional[str]: ...
    @property
    def spec(self) -> Dict[str, Any]: ...
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...

class Stepper:
    def step(self, n: int = ...) -> Optional[DiagnosticError]: ...
    def value(self, name: str) -> Optional[float]: ...
    def set_value(self, name: str, value: float) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def columns(self) -> List[str]: ...
    def finish(self, command_line: List[str] = ...) -> _Native: ...
