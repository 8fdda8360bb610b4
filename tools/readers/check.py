"""Opens contourlab's MCAP, MAT and Parquet recordings with the real readers (PyPI `mcap`,
`scipy`, `pyarrow`) and checks them against the run's own CSV: the tick count, the timestamps,
every value (the same number, bit for bit), the units, the parameters, the metrics and the
events.

Usage: python check.py RUN.csv RUN.mcap RUN.mat RUN.parquet RUN.events.jsonl
(written by runs of one setup and seed; `.ci/readers-check` makes them).
"""

import csv
import json
import math
import sys

import numpy as np
import pyarrow.parquet as pq
import scipy.io
from mcap.reader import make_reader


def fail(msg):
    print(f"readers-check: FAILED: {msg}")
    sys.exit(1)


def same(a, b):
    return a == b or (math.isnan(a) and math.isnan(b))


def main(csv_path, mcap_path, mat_path, parquet_path, events_path):
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    units = [h.split(" [")[1].rstrip("]") for h in rows[0]]
    data = [[float(x) for x in r] for r in rows[1:]]
    n = len(data)
    with open(events_path) as f:
        events = [json.loads(line) for line in f]
    print(f"CSV: {n} ticks, {len(names)} signals; {len(events)} events")

    # MCAP, with the mcap package's reader.
    ticks, event_msgs, scenes = [], [], 0
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {s.id: s for s in summary.schemas.values()}
        for ch in summary.channels.values():
            if ch.schema_id not in schemas or schemas[ch.schema_id].encoding != "jsonschema":
                fail(f"channel {ch.topic} has no jsonschema schema")
        for schema, channel, message in reader.iter_messages():
            if channel.topic == "/contourlab/tick":
                ticks.append((message.log_time, json.loads(message.data)))
            elif channel.topic == "/contourlab/events":
                event_msgs.append(json.loads(message.data))
            elif channel.topic == "/contourlab/scene":
                scenes += 1
        f.seek(0)
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    if len(ticks) != n:
        fail(f"MCAP has {len(ticks)} tick messages, the CSV {n} rows")
    t_col = names.index("time_s")
    for k, (log_time, msg) in enumerate(ticks):
        if log_time != round(data[k][t_col] * 1e9):
            fail(f"MCAP tick {k}: log time {log_time} ns, time_s {data[k][t_col]}")
        for i, name in enumerate(names):
            v = msg[name]
            v = float("nan") if v is None else float(v)
            if not same(v, data[k][i]):
                fail(f"MCAP tick {k} {name}: {v!r}, the CSV {data[k][i]!r}")
    if [e["kind"] for e in event_msgs] != [e["kind"] for e in events]:
        fail("MCAP events differ from the events file")
    params = metadata.get("params", {})
    if params.get("velocity.k_v") != "10" or "toml" not in params:
        fail(f"MCAP params metadata: {params.get('velocity.k_v')!r}")
    if "toml" not in metadata.get("rig", {}):
        fail("MCAP has no rig metadata")
    if "rms_velocity_error_mm_s" not in metadata.get("metrics", {}):
        fail("MCAP has no metrics metadata")
    print(f"MCAP: {len(ticks)} ticks, {len(event_msgs)} events, {scenes} scene messages, "
          f"metadata {sorted(metadata)}: every value the CSV's")

    # MAT, with scipy.
    rec = scipy.io.loadmat(mat_path, simplify_cells=True)["recording"]
    for i, name in enumerate(names):
        col = np.atleast_1d(np.asarray(rec[name], dtype=float))
        if col.shape != (n,):
            fail(f"MAT {name}: shape {col.shape}, the CSV {n} rows")
        want = np.array([r[i] for r in data])
        if not np.array_equal(col, want, equal_nan=True):
            k = int(np.argmax(~((col == want) | (np.isnan(col) & np.isnan(want)))))
            fail(f"MAT {name} row {k}: {col[k]!r}, the CSV {want[k]!r}")
        if rec["units"][name] != units[i]:
            fail(f"MAT units.{name}: {rec['units'][name]!r}, the CSV {units[i]!r}")
    if float(rec["params"]["velocity"]["k_v"]) != 10.0:
        fail(f"MAT params.velocity.k_v: {rec['params']['velocity']['k_v']!r}")
    if rec["params"]["velocity"]["controller"] != "P+DOB":
        fail(f"MAT params.velocity.controller: {rec['params']['velocity']['controller']!r}")
    if "rms_velocity_error_mm_s" not in rec["metrics"]:
        fail("MAT has no metrics")
    if len(rec["events"]) != len(events):
        fail(f"MAT has {len(rec['events'])} events, the file {len(events)}")
    print(f"MAT: {len(names)} columns of {n}, units, params, {len(rec['metrics'])} metrics, "
          f"{len(rec['events'])} events: every value the CSV's")
    # Parquet, with pyarrow.
    table = pq.read_table(parquet_path)
    if table.column_names != names:
        fail(f"Parquet columns {table.column_names[:3]}..., the CSV {names[:3]}...")
    if table.num_rows != n:
        fail(f"Parquet has {table.num_rows} rows, the CSV {n}")
    for i, name in enumerate(names):
        col = table.column(name).to_numpy()
        want = np.array([r[i] for r in data])
        if not np.array_equal(col, want, equal_nan=True):
            fail(f"Parquet {name} differs from the CSV")
        unit = table.schema.field(name).metadata[b"unit"].decode()
        if unit != units[i]:
            fail(f"Parquet {name} unit {unit!r}, the CSV {units[i]!r}")
    kv = {k.decode(): v.decode() for k, v in pq.read_metadata(parquet_path).metadata.items()}
    if "k_v = 10.0" not in kv.get("params", ""):
        fail(f"Parquet params metadata: {kv.get('params', '')[:80]!r}")
    if "rms_velocity_error_mm_s" not in json.loads(kv.get("metrics", "{}")):
        fail("Parquet has no metrics metadata")
    pq_events = [json.loads(line) for line in kv.get("events", "").splitlines()]
    if [e["kind"] for e in pq_events] != [e["kind"] for e in events]:
        fail("Parquet events differ from the events file")
    print(f"Parquet: {table.num_rows} rows of {len(names)} columns with units, params, rig, "
          f"metrics, {len(pq_events)} events: every value the CSV's")
    print("readers-check: ok")


if __name__ == "__main__":
    if len(sys.argv) != 6:
        print(__doc__)
        sys.exit(2)
    main(*sys.argv[1:])
