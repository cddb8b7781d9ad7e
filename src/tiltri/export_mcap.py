"""A run as MCAP (``.mcap``), the log format that Foxglove and PlotJuggler open: one channel per
logged signal, JSON-encoded messages with a JSON Schema each, the run's metadata in a Metadata record.

Layout (written by :func:`write`, read back by :func:`read`; ``tiltri.export`` calls both):

- channel ``/tiltri/SIGNAL`` per signal of ``tiltri.export.SIGNALS`` but ``t`` (``/tiltri/Z``,
  ``/tiltri/Omega``, ``/tiltri/rotor_speed``, ...), schema ``tiltri.SIGNAL`` (``jsonschema``),
  channel metadata ``unit``, ``signal`` and ``fields`` (the component fields, comma-separated);
- one message per controller sample on every channel: ``timestamp`` (``{"sec", "nsec"}``, the
  sample's time), ``t`` (the same time in seconds, the exact float), then one number per
  component, named by its label (``roll``, ``pitch``, ``yaw``; ``north``, ``east``, ``down``;
  ``T`` and the torques of a wrench; ``rotor_0`` .. ``rotor_2`` for the rotors), or ``value``
  for a scalar signal; log and publish time are the sample's time in integer nanoseconds,
  ``sequence`` the sample's index;
- each unit in the schema (every component's ``unit`` and ``description``) and in the channel's
  metadata;
- Metadata record ``tiltri``: scenario, controller, plant, status, reason, t_stop, tiltri
  (the version), as strings (``t_stop`` as the float's shortest exact decimal).

Numbers are written as Python's shortest decimal that reads back to the same float, so they
read back bit for bit. JSON has no NaN or Infinity: a non-finite component is written ``null``,
with beside it ``FIELD_note`` saying which value it was (``"NaN"``, ``"Infinity"``,
``"-Infinity"``), as ``--json`` outputs do; :func:`read` gives it back as that float.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

PREFIX = "/tiltri/"
_NOTE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}
_FLOAT_META = ("t_stop",)  #: metadata written as a float's repr and read back as a float


def field_name(label: str | None) -> str:
    """A component's field in a message: its label, ``rotor_N`` for a rotor index, ``value`` for a scalar."""
    if label is None:
        return "value"
    return f"rotor_{label}" if label.isdigit() else label


def _note(x: float) -> str:
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def _schema(name: str, unit: str, fields: list[str]) -> dict:
    props: dict = {
        "timestamp": {"type": "object", "title": "time", "description": "the sample's time",
                      "properties": {"sec": {"type": "integer", "minimum": 0},
                                     "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
        "t": {"type": "number", "unit": "s", "description": "time since the run's start [s]"},
    }
    for f in fields:
        # "number", not ["number", "null"]: Foxglove refuses a schema whose type is a list
        props[f] = {"type": "number", "unit": unit,
                    "description": f"{name}{'' if f == 'value' else ' ' + f} [{unit}]; null where non-finite ({f}_note)"}
    for f in fields:
        props[f"{f}_note"] = {"type": "string", "enum": list(_NOTE),
                              "description": f"beside a null {f}: the non-finite value it was"}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": f"tiltri.{name}",
            "description": f"{name} [{unit}], one message per controller sample",
            "type": "object", "properties": props, "required": ["timestamp", "t", *fields]}


def write(fh, arrays: dict[str, np.ndarray], signals: dict, meta: dict, library: str) -> None:
    """Write the signals in ``arrays`` (name -> (n,) or (n, k) array, ``t`` among them), their
    units and labels from ``signals`` (``tiltri.export.SIGNALS``) and ``meta`` to the binary file ``fh``."""
    from mcap.writer import Writer

    t = np.asarray(arrays["t"], dtype=float)
    ns = np.rint(t * 1e9).astype(np.int64)
    stamps = [f'{{"timestamp":{{"sec":{s // 1_000_000_000},"nsec":{s % 1_000_000_000}}},"t":{x!r}'
              for s, x in zip(ns.tolist(), t.tolist())]
    writer = Writer(fh)
    writer.start(profile="", library=library)
    channels = []  # (channel id, [per sample: the message's text after the time])
    for name, (unit, labels) in signals.items():
        if name == "t" or name not in arrays:
            continue
        fields = [field_name(label) for label in (labels or (None,))]
        a = np.asarray(arrays[name], dtype=float).reshape(len(t), len(fields))
        schema = _schema(name, unit, fields)
        sid = writer.register_schema(f"tiltri.{name}", "jsonschema", json.dumps(schema).encode())
        cid = writer.register_channel(PREFIX + name, "json", sid,
                                      {"unit": unit, "signal": name, "fields": ",".join(fields)})
        template = "".join(f',"{f}":%r' for f in fields) + "}"
        finite = np.isfinite(a).all(axis=1)
        rows = a.tolist()
        bodies = []
        for i, row in enumerate(rows):
            if finite[i]:
                bodies.append(template % tuple(row))
            else:  # null, and beside it which value it was
                parts = []
                for f, x in zip(fields, row):
                    parts.append(f',"{f}":{x!r}' if math.isfinite(x) else f',"{f}":null,"{f}_note":"{_note(x)}"')
                bodies.append("".join(parts) + "}")
        channels.append((cid, bodies))
    for i, (stamp, when) in enumerate(zip(stamps, ns.tolist())):
        for cid, bodies in channels:
            writer.add_message(cid, log_time=when, publish_time=when, sequence=i,
                               data=(stamp + bodies[i]).encode())
    writer.add_metadata("tiltri", {k: (repr(float(v)) if k in _FLOAT_META else ("" if v is None else str(v)))
                                   for k, v in meta.items()})
    writer.finish()


def read(path: str | Path, signals: dict) -> tuple[dict[str, np.ndarray], dict[str, str], dict]:
    """The columns (``t``, then ``SIGNAL_label`` or ``SIGNAL``, in ``signals``' order), their units
    and the run's metadata of a file :func:`write` wrote."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        channels = reader.get_summary().channels.values()
        units = {ch.topic: ch.metadata.get("unit", "") for ch in channels}
        messages: dict[str, list] = {ch.topic: [] for ch in channels}  # a run of no sample has channels still
        for _, channel, message in reader.iter_messages(log_time_order=False):
            messages[channel.topic].append((message.sequence, message.data))
        meta = {}
        for record in reader.iter_metadata():
            if record.name == "tiltri":
                meta = {k: (float(v) if k in _FLOAT_META else v) for k, v in record.metadata.items()}
    decoded = {topic: json.loads(b"[" + b",".join(data for _, data in sorted(rows, key=lambda r: r[0])) + b"]")
               for topic, rows in messages.items()}  # one parse per channel: far faster than one per message
    cols: dict[str, np.ndarray] = {}
    col_units: dict[str, str] = {}
    present = [name for name in signals if PREFIX + name in decoded]
    for name, (unit, labels) in signals.items():
        if name == "t":  # every message carries it: read from the first channel
            if present:
                cols["t"] = np.array([m["t"] for m in decoded[PREFIX + present[0]]], dtype=float)
                col_units["t"] = unit
            continue
        rows = decoded.get(PREFIX + name)
        if rows is None:
            continue
        for label in labels or (None,):
            f = field_name(label)
            column = f"{name}_{label}" if label is not None else name
            cols[column] = np.array([m[f] if m[f] is not None else _NOTE[m[f + "_note"]] for m in rows], dtype=float)
            col_units[column] = units.get(PREFIX + name, unit)
    return cols, col_units, meta
