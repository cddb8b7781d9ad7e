"""The key tables of docs/scenarios.md, generated from the core's parameter tables (tt_params.h).

``python -m tiltri.docs_tables docs/scenarios.md`` (``make docs``) rewrites every block of the page
between ``<!-- tables: NAME -->`` and ``<!-- end tables -->``; tests/test_docs_tables.py fails when
the page differs from what this writes. NAME is ``laws`` (one table per law beyond the paper, its
``[control.LAW]`` block) or ``section.S`` (the keys of section S the tables set: ``section.disturbance``).
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

from . import _core

_BLOCK = re.compile(r"(<!-- tables: ([\w.\[\]]+) -->\n)(.*?)(<!-- end tables -->)", re.S)


def _number(x: float) -> str:
    return f"{x:g}"


def _default(m: _core.Member) -> str:
    if m.required:
        return "required"
    dims = m.key_dims
    n = math.prod(dims) if dims else 1
    d = tuple(x / m.key_scale for x in (m.default * n if len(m.default) == 1 else m.default))
    return _number(d[0]) if not dims else "`[" + ", ".join(_number(x) for x in d) + "]`"


def _allowed(m: _core.Member) -> str:
    dims = m.key_dims
    return (f"{dims[0]} × " if dims else "") + str(m.key_interval)


def _unit(m: _core.Member) -> str:
    return m.unit.replace("rad", "deg", 1) if m.key_scale != 1 else m.unit


def section_table(section: str) -> str:
    """Markdown: the keys of one scenario section that the core's tables set."""
    rows = [m for t in _core.TABLES.values() for m in t.members if m.param and m.key.rsplit(".", 1)[0] == section]
    if not rows:
        raise ValueError(f"no table keys a member of section {section!r}")
    out = ["| key | member | unit | allowed | default | meaning |", "|---|---|---|---|---|---|"]
    seen = set()
    for m in rows:
        key = m.key.rsplit(".", 1)[1]
        if key in seen:
            continue
        seen.add(key)
        doc = m.doc.replace("|", "\\|")  # a bar in the meaning would end the cell
        out.append(f"| `{key}` | `{m.name}` | {_unit(m)} | {_allowed(m)} | {_default(m)} | {doc} |")
    return "\n".join(out) + "\n"


def law_tables() -> str:
    """Markdown: for each law beyond the paper, its block's keys with unit, range, default, meaning."""
    out = []
    for law, entry in _core.LAW_INFO.items():
        if entry.paper or not any(m.param and m.key.startswith(f"control.{law}.")
                                  for m in _core.TABLES[entry.params_type].members):
            continue
        header = entry.params_type.removesuffix("_params")
        out += [f"#### `[control.{law}]`: {entry.summary} (`{header}.h`)\n", section_table(f"control.{law}")]
    return "\n".join(out)


GENERATORS = {"laws": law_tables}


def render(text: str) -> str:
    """The page with every generated block written anew."""
    def one(m: re.Match) -> str:
        name = m.group(2)
        if name.startswith("section."):
            return m.group(1) + section_table(name.removeprefix("section.")) + m.group(4)
        if name not in GENERATORS:
            raise ValueError(f"unknown generated block {name!r} (known: {', '.join(GENERATORS)})")
        return m.group(1) + GENERATORS[name]() + "\n" + m.group(4)

    return _BLOCK.sub(one, text)


def main(argv: list[str] | None = None) -> int:
    paths = (argv if argv is not None else sys.argv[1:]) or ["docs/scenarios.md"]
    for p in map(Path, paths):
        text = p.read_text()
        new = render(text)
        if new != text:
            p.write_text(new)
            print(f"{p}: tables written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
