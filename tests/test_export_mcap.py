"""--save run.mcap: one JSON-encoded channel per logged signal with its unit, read back with the
mcap package's own reader to the Result's numbers bit for bit, and by read_result to the frame
the Parquet file gives."""

from __future__ import annotations

import dataclasses
import errno
import json
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader

import tiltri
from tiltri.export import SIGNALS, read_result
from tiltri.export_mcap import field_name

from helpers import PAPER, ROOT



def _strict(text):
    """json.loads that refuses NaN and Infinity, which are not JSON."""
    def refuse(token):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=refuse)


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """2 s of the paper's plant and of the rotor-level vehicle (its tail rotor fault, at 1 s), as scenario files."""
    folder = tmp_path_factory.mktemp("scenarios")
    files = {plant: folder / f"{plant}_short.toml" for plant in ("paper", "vehicle")}
    files["paper"].write_text(f'extends = "{PAPER}"\nname = "paper_short"\n[simulation]\nduration_s = 2.0\n')
    files["vehicle"].write_text(f'extends = "{PAPER.parent / "vehicle_paper.toml"}"\nname = "vehicle_short"\n'
                                '[simulation]\nduration_s = 2.0\n'
                                '[[vehicle.faults]]\ntime_s = 1.0\nrotor = 2\neffectiveness = 0.6\n')
    return files


@pytest.fixture(scope="module")
def vehicle_run(short):
    return tiltri.simulate(short["vehicle"], "rastc_nocuc")


def _read_raw(path):
    """Every channel of the file, read with the mcap package alone: topic -> (channel, schema, messages)."""
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        channels = {ch.topic: (ch, summary.schemas[ch.schema_id], []) for ch in summary.channels.values()}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            channels[channel.topic][2].append(message)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return channels, metadata, summary


def test_every_signal_is_a_channel_whose_messages_are_the_results_numbers(tmp_path, vehicle_run):
    res = vehicle_run
    out = tmp_path / "run.mcap"
    res.save(out)
    channels, metadata, summary = _read_raw(out)
    expected = {f"/tiltri/{name}" for name in SIGNALS if name != "t" and getattr(res, name, None) is not None}
    assert set(channels) == expected and "/tiltri/rotor_speed" in expected and "/tiltri/position" in expected
    n = len(res.t)
    ns = np.rint(res.t * 1e9).astype(np.int64)
    assert summary.statistics.message_count == n * len(expected)
    for topic, (channel, schema, messages) in channels.items():
        name = topic.removeprefix("/tiltri/")
        unit, labels = SIGNALS[name]
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema", topic
        assert channel.metadata["unit"] == unit and channel.metadata["signal"] == name, topic
        props = _strict(schema.data)["properties"]
        fields = [field_name(label) for label in (labels or (None,))]
        for f in fields:
            assert props[f]["unit"] == unit and f"[{unit}]" in props[f]["description"], (topic, f)
        assert props["t"]["unit"] == "s"
        # Foxglove reads a property's type only as one of these names (a list such as
        # ["number", "null"] makes it refuse the channel)
        assert all(p["type"] in ("number", "integer", "string", "object") for p in props.values()), topic
        assert props["timestamp"]["properties"]["nsec"]["type"] == "integer"
        assert len(messages) == n, topic
        log = np.array([m.log_time for m in messages])
        assert np.all(np.diff(log) > 0) and np.array_equal(log, ns), topic
        assert [m.publish_time for m in messages] == log.tolist() and [m.sequence for m in messages] == list(range(n))
        body = [_strict(m.data) for m in messages]
        assert [b["timestamp"]["sec"] * 1_000_000_000 + b["timestamp"]["nsec"] for b in body] == ns.tolist(), topic
        np.testing.assert_array_equal(_bits([b["t"] for b in body]), _bits(res.t), err_msg=topic)
        values = np.asarray(getattr(res, name), dtype=float).reshape(n, -1)
        assert set(body[0]) == {"timestamp", "t", *fields}, topic
        for i, f in enumerate(fields):
            np.testing.assert_array_equal(_bits([b[f] for b in body]), _bits(values[:, i]), err_msg=f"{topic} {f}")
    assert {k: v for k, v in metadata["tiltri"].items() if k != "t_stop"} == {
        "scenario": "vehicle_short", "controller": "rastc_nocuc", "plant": "vehicle", "status": "completed",
        "reason": "", "tiltri": tiltri.__version__}
    assert float(metadata["tiltri"]["t_stop"]) == res.t_stop
    # the rotor and wrench components are named fields
    assert set(_strict(channels["/tiltri/rotor_speed"][2][0].data)) == {"timestamp", "t", "rotor_0", "rotor_1", "rotor_2"}
    assert set(_strict(channels["/tiltri/wrench"][2][0].data)) == {"timestamp", "t", "T", "roll", "pitch", "yaw"}
    assert set(_strict(channels["/tiltri/theta_norm"][2][0].data)) == {"timestamp", "t", "value"}


@pytest.mark.parametrize("plant", ["paper", "vehicle"])
def test_read_result_gives_the_frame_of_the_parquet_file(tmp_path, short, plant):
    res = tiltri.simulate(short[plant], "rastc_nocuc")
    res.save(tmp_path / "run.mcap")
    res.save(tmp_path / "run.parquet")
    df, ref = read_result(tmp_path / "run.mcap"), read_result(tmp_path / "run.parquet")
    assert list(df.columns) == list(ref.columns) and len(df) == len(res.t) == 2001
    np.testing.assert_array_equal(_bits(df.to_numpy()), _bits(ref.to_numpy()))
    assert df.attrs["units"] == ref.attrs["units"] and df.attrs["metadata"] == ref.attrs["metadata"]
    assert ("rotor_speed_2" in df) == (plant == "vehicle") and df.attrs["units"]["Omega_yaw"] == "rad/s"


def test_non_finite_values_are_null_with_a_note_and_read_back(tmp_path, vehicle_run):
    Z = vehicle_run.Z.copy()
    Z[5, 0], Z[6, 1], Z[7, 2] = np.nan, np.inf, -np.inf
    thrust = vehicle_run.thrust.copy()
    thrust[-1, 2] = np.nan
    res = dataclasses.replace(vehicle_run, Z=Z, thrust=thrust)
    out = tmp_path / "bad.mcap"
    res.save(out)
    channels, _, _ = _read_raw(out)
    z = [_strict(m.data) for m in channels["/tiltri/Z"][2]]  # strict: the file is valid JSON throughout
    assert z[5]["roll"] is None and z[5]["roll_note"] == "NaN" and z[5]["pitch"] == Z[5, 1]
    assert (z[6]["pitch"], z[6]["pitch_note"]) == (None, "Infinity")
    assert (z[7]["yaw"], z[7]["yaw_note"]) == (None, "-Infinity")
    assert "roll_note" not in z[4] and "rotor_2_note" in _strict(channels["/tiltri/thrust"][2][-1].data)
    df = read_result(out)
    assert np.isnan(df["Z_roll"][5]) and df["Z_pitch"][6] == np.inf and df["Z_yaw"][7] == -np.inf
    assert np.isnan(df["thrust_2"].iloc[-1])
    np.testing.assert_array_equal(df["Z_roll"].to_numpy(), Z[:, 0])
    np.testing.assert_array_equal(df["thrust_2"].to_numpy(), thrust[:, 2])


def test_a_run_of_no_sample_reads_back_with_its_columns(tmp_path, vehicle_run):
    empty = dataclasses.replace(vehicle_run, **{name: getattr(vehicle_run, name)[:0] for name in SIGNALS
                                                if getattr(vehicle_run, name, None) is not None})
    empty.save(tmp_path / "e.mcap")
    empty.save(tmp_path / "e.parquet")
    df, ref = read_result(tmp_path / "e.mcap"), read_result(tmp_path / "e.parquet")
    assert len(df) == 0 and list(df.columns) == list(ref.columns) and df.attrs == ref.attrs


def test_a_write_that_fails_leaves_no_file_and_the_old_one_whole(tmp_path, vehicle_run, monkeypatch):
    import mcap.writer

    out = tmp_path / "run.mcap"
    out.write_bytes(b"the earlier file")

    def full(self, *a, **k):  # after every message was written: only the footer's part is left
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(mcap.writer.Writer, "add_metadata", full)
    with pytest.raises(OSError):
        vehicle_run.save(out)
    assert out.read_bytes() == b"the earlier file" and [p.name for p in tmp_path.iterdir()] == ["run.mcap"]


def test_a_failed_mcap_save_in_run_exits_74_with_one_line_and_one_json_object(tmp_path, short, monkeypatch, capsys):
    import mcap.writer

    from tiltri import cli

    def full(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(mcap.writer.Writer, "add_metadata", full)
    out = tmp_path / "out" / "run.mcap"
    code = cli.main(["run", str(short["paper"]), "--controller", "smc", "--save", str(out), "--json"])
    stdout, err = capsys.readouterr()
    assert code == 74 and err.strip().splitlines() == [
        f"error: tiltri run: --save {out}: cannot be written (No space left on device); nothing was saved"]
    record = json.loads(stdout)
    assert record["status"] == "error" and record["error"]["file"] == str(out) and "saved" not in record
    assert not out.exists() and not list(out.parent.iterdir())


def test_tiltri_run_save_mcap_writes_the_runs_signals(tmp_path, short):
    out = tmp_path / "run.mcap"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(short["paper"]), "--controller", "smc",
                           "--save", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0 and f"wrote {out}" in proc.stdout, proc.stderr
    res = tiltri.simulate(short["paper"], "smc")
    df = read_result(out)
    np.testing.assert_array_equal(_bits(df["u_roll"]), _bits(res.u[:, 0]))
    np.testing.assert_array_equal(_bits(df["t"]), _bits(res.t))
    assert df.attrs["units"]["e2_pitch"] == "rad/s" and df.attrs["metadata"]["controller"] == "smc"


def test_an_mcap_save_that_cannot_be_written_is_refused_before_the_run_with_one_line():
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--save", "/proc/x.mcap"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == "", proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "error: tiltri run: --save = '/proc/x.mcap': cannot be written (No such file or directory)"]
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--save", "/proc/x.mcap", "--json"],
                          capture_output=True, text=True)
    record = json.loads(proc.stdout)
    assert proc.returncode == 2 and record["status"] == "error" and record["error"]["field"] == "--save"


def test_docs_export_md_lists_every_signal_with_its_unit():
    rows = [line for line in (ROOT / "docs" / "export.md").read_text().splitlines() if line.startswith("| `")]
    for name, (unit, _labels) in SIGNALS.items():
        row = next((r for r in rows if f"`{name}`" in r.split("|")[1]), None)
        assert row is not None, f"docs/export.md does not list {name}"
        assert unit in row.split("|")[2], f"docs/export.md gives {name} another unit than {unit}"
