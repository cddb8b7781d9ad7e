"""Time series out: Result.to_pandas() and tiltri run --save to .parquet, .csv and .mat, read back
to the same numbers."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.io import loadmat

import tiltri
from tiltri.export import SIGNALS, read_result

from helpers import PAPER


def test_to_pandas_has_every_signal_with_its_unit(paper_runs):
    res = paper_runs["rastc"]
    df = res.to_pandas()
    assert len(df) == 20001 and df.attrs["metadata"]["controller"] == "rastc"
    np.testing.assert_array_equal(df["Z_pitch"].to_numpy(), res.Z[:, 1])
    np.testing.assert_array_equal(df["u_yaw"].to_numpy(), res.u[:, 2])
    np.testing.assert_array_equal(df["th1_hat"].to_numpy(), res.th1_hat)
    assert df.attrs["units"]["Omega_roll"] == "rad/s" and df.attrs["units"]["u_roll"] == "N m"
    assert "position_north" not in df  # the paper's plant has no translation


@pytest.mark.parametrize("suffix", [".parquet", ".csv", ".mat"])
def test_run_save_writes_a_file_that_reads_back_to_the_same_numbers(tmp_path, suffix):
    out = tmp_path / f"run{suffix}"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--controller", "smc",
                           "--save", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    res = tiltri.simulate(PAPER, "smc")
    if suffix == ".mat":
        mat = loadmat(out)
        np.testing.assert_array_equal(mat["u"], res.u)
        np.testing.assert_array_equal(mat["t"][:, 0], res.t)
        assert str(mat["units"]["Omega"][0, 0][0]) == "rad/s"
        return
    df = read_result(out)
    np.testing.assert_array_equal(df["u_roll"].to_numpy(), res.u[:, 0])
    np.testing.assert_array_equal(df["e1_yaw"].to_numpy(), res.e1[:, 2])
    assert df.attrs["units"]["e2_pitch"] == SIGNALS["e2"][0] and df.attrs["metadata"]["status"] == "completed"


@pytest.mark.parametrize("plant", ["paper", "vehicle"])
def test_the_three_formats_read_back_to_one_frame(tmp_path, plant):
    """read_result gives the same columns, numbers, units and metadata from .parquet, .csv and .mat."""
    scenario = PAPER if plant == "paper" else PAPER.parent / "vehicle_rotor_fault.toml"
    res = tiltri.simulate(scenario, "rastc_nocuc")
    frames = {}
    for suffix in (".parquet", ".csv", ".mat"):
        res.save(tmp_path / f"run{suffix}")
        frames[suffix] = read_result(tmp_path / f"run{suffix}")
    ref = res.to_pandas()
    for suffix, df in frames.items():
        assert list(df.columns) == list(ref.columns), suffix
        np.testing.assert_array_equal(df.to_numpy(), ref.to_numpy(), err_msg=suffix)
        assert df.attrs["units"] == ref.attrs["units"], suffix
        assert df.attrs["metadata"] == ref.attrs["metadata"], suffix
    assert "rotor_speed_2" in frames[".mat"] if plant == "vehicle" else "rotor_speed_2" not in frames[".mat"]


def test_a_vehicle_run_exports_its_rotor_signals(tmp_path):
    out = tmp_path / "v.parquet"
    res = tiltri.simulate(PAPER.parent / "vehicle_rotor_fault.toml", "rastc_nocuc")
    res.save(out)
    df = read_result(out)
    np.testing.assert_array_equal(df["rotor_speed_2"].to_numpy(), res.rotor_speed[:, 2])
    np.testing.assert_array_equal(df["wrench_T"].to_numpy(), res.wrench[:, 0])
    assert df.attrs["units"]["position_down"] == "m" and df.attrs["metadata"]["plant"] == "vehicle"


def test_an_unknown_suffix_is_a_usage_error():
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--save", "run.xlsx"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and ".parquet, .csv, .mat or .mcap" in proc.stderr and "Traceback" not in proc.stderr
