"""Atomic file output: every file appears whole or not at all.

A file is written to a temporary file beside its destination and renamed into place. The
temporary file is created private (mode 0600); before the rename it is given the mode that
``open()`` would have given it, 0666 less the process's umask (0644 under the usual 022).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator


def _read_umask() -> int:
    """The process's umask, read without changing it where the system tells it (Linux)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o077)  # elsewhere: set and restore; a file made meanwhile is only more private
    os.umask(old)
    return old


FILE_MODE = 0o666 & ~_read_umask()  # read once, at import


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically,
    with mode :data:`FILE_MODE`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, FILE_MODE)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def finite_json(obj: Any) -> Any:
    """obj with every non-finite float replaced by None (JSON has no NaN or Infinity): in a dict,
    key = null and, beside it, ``key_note`` saying which value it was ("NaN", "Infinity",
    "-Infinity"); in a list, null at its place and, in the enclosing dict, ``key_notes`` listing
    the places."""
    def note(x: float) -> str:
        return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")

    def walk(v: Any) -> tuple[Any, Any]:  # (clean value, note or None)
        if isinstance(v, float) and not math.isfinite(v):
            return None, note(v)
        if isinstance(v, dict):
            out: dict = {}
            for k, x in v.items():
                clean, why = walk(x)
                out[k] = clean
                if why is not None:
                    out[f"{k}_note" if not isinstance(why, dict) else f"{k}_notes"] = why
            return out, None
        if isinstance(v, (list, tuple)):
            items, notes = [], {}
            for i, x in enumerate(v):
                clean, why = walk(x)
                items.append(clean)
                if why is not None:
                    notes[str(i)] = why
            return items, (notes or None)
        return v, None

    clean, why = walk(obj)
    return clean if why is None else {"value": clean, "value_notes": why}


def json_text(obj: Any, **kw: Any) -> str:
    """json.dumps of finite_json(obj): always valid JSON (allow_nan=False)."""
    return json.dumps(finite_json(obj), allow_nan=False, **kw)
