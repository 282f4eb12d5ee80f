"""The exception and warning classes of tensile (pure Python, so they pickle by reference)."""

from __future__ import annotations

from typing import Any, Dict, List, Optional


class DiagnosticError(Exception):
    """A coded tensile diagnostic, raised when a network, controller, model or scenario does
    not load, compile or bind, or an option value is wrong; also the ``failure`` of a run that
    stopped early (see :class:`tensile.Outcome`).

    ``code`` (``"E220"``), ``message``, ``file``, ``line`` and ``column`` (1-based; None
    without a place), ``hint`` describe the first error; ``diagnostics`` lists them all as
    dicts with the same keys (plus ``severity`` and ``notes``); ``rendered`` is the text the
    command line prints (the source line with the place underlined); ``str(err)`` is it.
    A runtime failure also has ``time`` (simulated seconds) and, for :meth:`Network.run`,
    ``trace`` (the rows before the failure).
    """

    def __init__(self, rendered: str, diagnostics: List[Dict[str, Any]]):
        super().__init__(rendered, diagnostics)
        self.rendered = rendered
        self.diagnostics = list(diagnostics)
        errors = [d for d in self.diagnostics if d.get("severity") == "error"] or self.diagnostics
        first = errors[0] if errors else {}
        self.code: Optional[str] = first.get("code")
        self.message: str = first.get("message", "")
        self.file: Optional[str] = first.get("file")
        self.line: Optional[int] = first.get("line")
        self.column: Optional[int] = first.get("column")
        self.hint: Optional[str] = first.get("hint")

    def __str__(self) -> str:
        return self.rendered.rstrip("\n") or f"[{self.code}] {self.message}"

    def __repr__(self) -> str:
        where = f" at {self.file}:{self.line}:{self.column}" if self.file else ""
        return f"DiagnosticError({self.code}: {self.message!r}{where})"


class DiagnosticWarning(UserWarning):
    """A tensile warning (W201: a define nothing declares or uses; W601: a controller that
    drives no plant input), issued through :mod:`warnings` when a network or simulation loads."""
