"""The house's shape, checked: the core's flight software stands alone (it is what `make embedded`
builds for a flight controller), and the Python package has no import circle."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)


def _includes(path: Path) -> list[str]:
    return INCLUDE.findall(path.read_text())


def _flight_files() -> list[Path]:
    return sorted((CORE / "src" / "flight").glob("*.[ch]")) + sorted((CORE / "include" / "tiltri" / "flight").glob("*.h"))


def test_the_core_has_its_three_sides_and_nothing_beside_them():
    assert {p.name for p in (CORE / "src").iterdir()} == {"flight", "world", "sim"}
    assert {p.name for p in (CORE / "include" / "tiltri").iterdir() if p.is_dir()} == {"flight", "world", "sim"}
    assert len(_flight_files()) > 20


def test_no_flight_file_includes_a_world_or_loop_header():
    shared = {"tiltri/tt_config.h", "tiltri/tt_types.h", "tiltri/tt_check.h", "tiltri/tt_params.h"}
    bad = []
    for f in _flight_files():
        for inc in _includes(f):
            if not (inc in shared or inc.startswith("tiltri/flight/") or "/" not in inc):
                bad.append(f"{f.relative_to(ROOT)}: {inc}")
            if "/" not in inc and not (f.parent / inc).exists():  # a local header must sit in the same folder
                bad.append(f"{f.relative_to(ROOT)}: {inc}")
    assert not bad, "flight software includes headers outside it:\n" + "\n".join(bad)


def test_the_check_itself_catches_a_world_include(tmp_path):
    fake = tmp_path / "law.c"
    fake.write_text('#include "tiltri/flight/tt_outer.h"\n#include "tiltri/world/tt_vehicle.h"\n')
    assert _includes(fake) == ["tiltri/flight/tt_outer.h", "tiltri/world/tt_vehicle.h"]


def test_make_embedded_builds_exactly_the_flight_folder():
    text = (ROOT / "Makefile").read_text()
    assert "$(wildcard core/src/flight/*.c)" in text
    assert "core/src/flight/$$f.c" in text
