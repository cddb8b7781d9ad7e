"""The errors and warnings of a file tiltri reads: they name the file, the field, the value and
what is allowed."""

from __future__ import annotations

import warnings
from typing import Any

__all__ = ["ScenarioError", "ScenarioWarning"]


def _show(value: Any) -> str:
    """A value for a message: in full when short, summarised when long (never a 29 kB array)."""
    if isinstance(value, bool):  # as the file writes it
        return "true" if value else "false"
    if isinstance(value, (list, tuple)) and len(value) > 6:
        return f"<{len(value)} entries: {value[0]!r}, {value[1]!r}, ..., {value[-1]!r}>"
    text = repr(value)
    return text if len(text) <= 120 else text[:100] + f"... ({len(text)} characters)"


class ScenarioError(ValueError):
    """A scenario (or campaign) file that cannot be used.

    Attributes
    ----------
    source : str
        The file, or ``"<string>"``.
    field : str
        Dotted path of the offending entry, e.g. ``actuator_fault.effectiveness[0]``.
    value : Any
        The value found there (``None`` when the key is missing).
    allowed : str
        What would have been accepted.
    """

    def __init__(self, source: str, field: str, value: Any, allowed: str):
        self.source, self.field, self.value, self.allowed = source, field, value, allowed
        shown = "" if value is None else f" = {_show(value)}"
        super().__init__(f"{source}: {field}{shown}: {allowed}")

    def __reduce__(self):  # travels whole between processes (a campaign's workers and its driver)
        return type(self), (self.source, self.field, self.value, self.allowed)


class ScenarioWarning(UserWarning):
    """A setting that is accepted but probably not meant (outside the paper's stated range, or
    without effect); same attributes as :class:`ScenarioError`."""

    def __init__(self, source: str, field: str, value: Any, note: str):
        self.source, self.field, self.value, self.note = source, field, value, note
        super().__init__(f"{source}: {field} = {_show(value)}: {note}")


def _warn(source: str, field: str, value: Any, note: str) -> None:
    warnings.warn(ScenarioWarning(source, field, value, note), stacklevel=4)
