"""The numbers the docs quote from the program, read back and recomputed (tests/test_doc_numbers.py).

A page marks each number a study or a run produces with an HTML comment right after it, which
Markdown does not render:

    RASTC has the lowest ISE (7.503<!--= vehicle: R["tilt_all", "rastc", "healthy"].metrics.ise_deg2s -->)

``vehicle:`` names the namespace (:func:`namespace`) and the rest is a Python expression over it.
A table gets one mark on the line before it, with ``{0}``, ``{1}`` ... standing for its first
cells (the row's key) and one expression per further column, separated by ``;`` (``-``: not
checked). A cell ``a / b / c`` is checked against a tuple; ``never`` or ``nan`` against NaN:

    <!--=table paper: R[{0}].metrics.ise_rad2s ; R[{0}].metrics.ise_deg2s -->
    | law | ISE [rad²·s] | ISE [deg²·s] |
    |---|---|---|
    | rastc | 0.002142 | 7.033 |

A quoted number agrees when it is the computed value to the digits it shows: within half a unit
of its last digit (``7.033``: 5e-4; ``2.1423e-3``: 5e-8; ``13``: 0.5).

Between ``<!-- numbers -->`` and ``<!-- end numbers -->`` every number with a decimal point and
three or more significant digits outside code must carry a mark, so that a figure cannot go
stale unmarked.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

NUMBER = r"[-+−]?\d+(?:\.\d+)?(?:e[-+−]?\d+)?"
_INLINE = re.compile(rf"(?P<num>{NUMBER})<!--=\s*(?P<ns>\w+):\s*(?P<expr>.*?)\s*-->", re.S)
_TABLE = re.compile(r"^<!--=table\s+(?P<ns>\w+):\s*(?P<expr>.*?)\s*-->\s*$")
_REGION = re.compile(r"<!-- numbers -->(?P<body>.*?)<!-- end numbers -->", re.S)
_CODE = re.compile(r"```.*?```|`[^`\n]*`", re.S)
_MARK = re.compile(r"<!--=.*?-->", re.S)
_BARE = re.compile(r"(?<![\w.^/])(\d+\.\d+(?:e[-+]?\d+)?)(?![\w.])")


@dataclass(frozen=True)
class Quote:
    """One quoted number: where it is, its text, the namespace and expression of its value."""

    path: Path
    line: int
    text: str
    ns: str
    expr: str

    def where(self) -> str:
        return f"{self.path.name}:{self.line}"


def _float(text: str) -> float:
    return float(text.replace("−", "-"))


def tolerance(text: str) -> float:
    """Half a unit of the last digit the quoted number shows."""
    text = text.replace("−", "-").lstrip("+-")
    mantissa, _, exponent = text.partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exponent) if exponent else 0) * (1 + 1e-9)


def agrees(text: str, value: Any) -> bool:
    """The quoted text is the computed value to the digits it shows (``never``/``nan``: NaN)."""
    text = text.strip()
    if text.lower() in ("never", "nan", "—"):
        return isinstance(value, float) and math.isnan(value)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(value) and abs(_float(text) - value) <= tolerance(text)


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def inline_quotes(path: Path) -> list[Quote]:
    text = path.read_text()
    return [Quote(path, _line_of(text, m.start()), m["num"], m["ns"], " ".join(m["expr"].split()))
            for m in _INLINE.finditer(text)]


def table_quotes(path: Path) -> list[Quote]:
    """Every checked cell of every marked table, as a Quote whose expression is the cell's."""
    lines = path.read_text().splitlines()
    quotes = []
    for i, line in enumerate(lines):
        m = _TABLE.match(line.strip())
        if not m:
            continue
        columns = [c.strip() for c in m["expr"].split(";")]
        nkey = len(set(re.findall(r"\{(\d+)\}", m["expr"])))
        rows = []
        for row in lines[i + 1:]:
            if not row.lstrip().startswith("|"):
                break
            rows.append(row)
        for k, row in enumerate(rows[2:], start=i + 4):  # the header and its rule come first
            cells = [c.strip() for c in row.strip().strip("|").split("|")]
            key = [repr(c) for c in cells[:nkey]]
            for cell, expr in zip(cells[nkey:], columns, strict=True):
                if expr != "-":
                    quotes.append(Quote(path, k, cell, m["ns"], expr.format(*key)))
    return quotes


def unmarked(path: Path) -> list[tuple[int, str]]:
    """Numbers of three or more significant digits in a ``numbers`` region that carry no mark."""
    text = path.read_text()
    found = []
    for region in _REGION.finditer(text):
        body = region["body"]
        offset = region.start("body")
        # drop code, marks and the numbers they mark, and marked tables (their cells are checked)
        blank = lambda m: " " * (m.end() - m.start())  # noqa: E731
        body = _CODE.sub(blank, body)
        body = re.sub(rf"{NUMBER}<!--=.*?-->", blank, body, flags=re.S)
        body = re.sub(r"<!--=table.*?-->\n(?:[ \t]*\|.*\n?)*", blank, body)
        body = _MARK.sub(blank, body)
        for m in _BARE.finditer(body):
            digits = m[1].partition("e")[0].replace(".", "").lstrip("0")
            if len(digits) >= 3:
                found.append((_line_of(text, offset + m.start()), m[1]))
    return found


def check(paths: list[Path], namespaces: dict[str, Callable[[], dict]]) -> list[str]:
    """One line per quoted number that does not agree with the program (or cannot be computed)."""
    built: dict[str, dict] = {}
    failures = []
    for path in paths:
        for q in inline_quotes(path) + table_quotes(path):
            if q.ns not in namespaces:
                failures.append(f"{q.where()}: {q.text}: unknown namespace {q.ns!r}")
                continue
            if q.ns not in built:
                built[q.ns] = namespaces[q.ns]()
            try:
                value = eval(q.expr, dict(built[q.ns]))  # noqa: S307 - the repository's own pages
            except Exception as exc:  # noqa: BLE001 - reported with the quote
                failures.append(f"{q.where()}: {q.text}: {q.expr}: {type(exc).__name__}: {exc}")
                continue
            parts = [p.strip() for p in q.text.split("/")] if " / " in q.text else [q.text]
            values = list(value) if len(parts) > 1 else [value]
            if len(parts) != len(values) or not all(agrees(p, v) for p, v in zip(parts, values)):
                failures.append(f"{q.where()}: quoted {q.text}, the program gives {value!r} ({q.expr})")
    return failures
