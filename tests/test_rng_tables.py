"""The ziggurat's tables in core/src/world/rng_ziggurat.h are what core/tools/ziggurat_tables.py writes, and
they describe 256 layers of equal area under exp(-x^2/2)."""

from __future__ import annotations

import math
import subprocess
import sys

from helpers import ROOT

SCRIPT = ROOT / "core" / "tools" / "ziggurat_tables.py"
HEADER = ROOT / "core" / "src" / "world" / "rng_ziggurat.h"


def test_the_committed_tables_are_the_scripts_output():
    out = subprocess.run([sys.executable, str(SCRIPT)], check=True, capture_output=True, text=True).stdout
    assert out == HEADER.read_text()


def test_the_layers_have_equal_area_and_nest():
    text = HEADER.read_text()

    def table(name):
        body = text.split(f"{name}[256] = {{", 1)[1].split("};", 1)[0]
        return [x.strip() for x in body.replace("\n", " ").split(",") if x.strip()]

    w = [float.fromhex(x) * 2.0**52 for x in table("zig_w")]  # x_i (w[0]: the base's width V / f(R))
    f = [float.fromhex(x) for x in table("zig_f")]
    k = [int(x.removeprefix("UINT64_C(").removesuffix(")"), 16) for x in table("zig_k")]
    r = w[255]
    v = r * math.exp(-0.5 * r * r) + math.sqrt(math.pi / 2) * math.erfc(r / math.sqrt(2))
    assert math.isclose(w[0] * f[255], v, rel_tol=1e-14)  # the base: [0, V / f(R)] x [0, f(R)]
    for i in range(1, 256):  # layer i: [0, x_i] x [f(x_i), f(x_{i-1})], f(x_0) = 1
        assert math.isclose(w[i] * (f[i - 1] - f[i]), v, rel_tol=1e-9), i
        assert math.isclose(f[i], math.exp(-0.5 * w[i] * w[i]), rel_tol=1e-14), i
    for i in range(2, 256):  # the inner rectangle of layer i lies below x_{i-1}
        assert abs(k[i] - w[i - 1] / w[i] * 2.0**52) <= 2, i
        assert w[i - 1] < w[i]
    assert k[1] == 0 and w[255] == 3.6541528853610088
