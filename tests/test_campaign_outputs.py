"""What a campaign leaves on disk: file modes under the umask, and results that pandas reads."""

from __future__ import annotations

import re
import stat
import subprocess
import sys
import textwrap
from importlib.metadata import requires
from pathlib import Path

import pytest

from tiltri.campaign import load_campaign, run_campaign
from tiltri.metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES

from helpers import PAPER


def _campaign(folder: Path, samples: int, chunk: int, controllers=("rastc", "smc")) -> Path:
    (folder / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 0.5\n')
    path = folder / "campaign.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "outputs"
        base = "short.toml"
        controllers = {list(controllers)!r}
        samples = {samples}
        seed = 1
        chunk_size = {chunk}

        [[parameter]]
        path = "actuator_fault.effectiveness[0]"
        distribution = "uniform"
        low = 0.5
        high = 1.0

        [[parameter]]
        path = "uncertainty.coefficient"
        distribution = "normal"
        mean = 2.0
        std = 0.5
        low = 0.0
        high = 4.0
        """).replace("'", '"'))
    return path


@pytest.mark.parametrize("umask", [0o022, 0o077], ids=["umask022", "umask077"])
def test_every_output_file_gets_the_mode_the_umask_gives(tmp_path, umask):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(_campaign(tmp_path, 2, 1, ("rastc",))),
                           "--out", str(out), "--workers", "1"], capture_output=True, text=True, umask=umask)
    assert proc.returncode == 0, proc.stderr
    files = {p.relative_to(out).as_posix(): stat.S_IMODE(p.stat().st_mode) for p in out.rglob("*") if p.is_file()}
    assert set(files) == {"manifest.json", "summary.csv", "results/chunk-000000.parquet",
                          "results/chunk-000001.parquet", "ise_cdf.png", "ise_cdf.pdf",
                          "ise_vs_min_effectiveness.png", "ise_vs_min_effectiveness.pdf"}
    assert {name: oct(mode) for name, mode in files.items()} == {name: oct(0o666 & ~umask) for name in files}
    for folder in (out, out / "results"):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o777 & ~umask


def test_pandas_reads_the_results_folder(tmp_path):
    declared = {re.match(r"[A-Za-z0-9_.-]+", r)[0].lower() for r in requires("tiltri") if "extra ==" not in r}
    assert {"pandas", "scipy"} <= declared  # what the docs and the sampler use is a dependency
    import pandas as pd

    out = run_campaign(load_campaign(_campaign(tmp_path, 7, 3)), tmp_path / "out", workers=1, progress=False,
                       report=False)
    df = pd.read_parquet(out / "results").sort_values(["sample", "controller"], ignore_index=True)
    values = ["actuator_fault.effectiveness[0]", "uncertainty.coefficient"]
    assert list(df.columns) == ["sample", "controller", *values, *METRIC_NAMES, *RESPONSE_METRIC_NAMES, "status",
                                "t_stop", "reason", "min_effectiveness"]
    assert list(zip(df["sample"], df["controller"])) == [(i, c) for i in range(7) for c in ("rastc", "smc")]
    assert df["sample"].dtype == "int64"
    for col in [*values, *METRIC_NAMES, *RESPONSE_METRIC_NAMES, "t_stop", "min_effectiveness"]:
        assert df[col].dtype == "float64", col
    for col in ("controller", "status", "reason"):
        assert pd.api.types.is_string_dtype(df[col]), col
    assert set(df["status"]) == {"completed"} and (df["uncertainty.coefficient"].between(0.0, 4.0)).all()
