"""A co-simulation master in Python on fmpy's FMU2Slave that follows the algorithm of
`fopid simulate` (tools/src/master/run.rs) call for call, written independently of it:

1. instantiate every FMU in file order, setupExperiment(t0, stop), set the start values,
   enterInitializationMode on all;
2. apply the external signals at t0, exchange the connections, exitInitializationMode on all;
3. for k = 0..n: t = t0 + k*h; apply the signals; exchange the connections in an order where
   each comes after the connections feeding the inputs its source output depends on
   (ModelStructure); record; doStep(t, h) on every instance in file order;
4. at t_n: signals, exchange, record; terminate; free.

The tests compare its trajectories with the Rust master's; the benchmark times it.
"""

import pathlib
import shutil
import tempfile
import tomllib

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Instance:
    def __init__(self, name, path):
        self.name = name
        self.dir = tempfile.mkdtemp(prefix="fopid-pymaster-")
        extract(str(path), self.dir)
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(loggingOn=False)

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(round(value))])
        else:
            self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return float(self.fmu.getInteger([v.valueReference])[0])
        return float(self.fmu.getBoolean([v.valueReference])[0])

    def depends_on(self, output):
        """The input names an output depends on directly (all inputs if not stated)."""
        inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        for u in self.md.outputs:
            if u.variable.name == output:
                if u.dependencies is None:
                    return inputs
                return [d.name for d in u.dependencies if d.causality == "input"]
        return inputs

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def ordered(connections, instances):
    """Connections sorted so each follows those feeding the inputs its source depends on."""
    pending = list(connections)
    done = []
    while pending:
        progressed = False
        for c in list(pending):
            src_inst, src_var = c[0].split(".", 1)
            needs = {f"{src_inst}.{i}" for i in instances[src_inst].depends_on(src_var)}
            feeders = [d for d in connections if d[1] in needs]
            if all(f in done for f in feeders):
                done.append(c)
                pending.remove(c)
                progressed = True
        if not progressed:
            raise RuntimeError(f"algebraic loop among {pending}")
    return done


def run(system_path, overrides=None, events=None, record=None):
    """Runs the system file; `overrides` maps instance.variable to a start value applied after
    the file's; `events` maps instance.variable to [(step, value), ...]. Returns the column
    names (time first) and the rows."""
    system_path = pathlib.Path(system_path)
    spec = tomllib.loads(system_path.read_text())
    exp = spec["experiment"]
    t0, stop, h = exp.get("start", 0.0), exp["stop"], exp["step"]
    n = round((stop - t0) / h)
    instances = {}
    for f in spec["fmu"]:
        instances[f["name"]] = Instance(f["name"], system_path.parent / f["path"])
    try:
        for inst in instances.values():
            inst.fmu.setupExperiment(startTime=t0, stopTime=stop)
        starts = [(f"{f['name']}.{k}", v) for f in spec["fmu"] for k, v in f.get("start", {}).items()]
        starts += list((overrides or {}).items())
        for full, value in starts:
            name, var = full.split(".", 1)
            instances[name].set(var, value)
        for inst in instances.values():
            inst.fmu.enterInitializationMode()
        connections = ordered([(c["from"], c["to"]) for c in spec.get("connection", [])], instances)
        events = events or {}
        cursors = {k: 0 for k in events}
        table = csv_input(system_path.parent / spec["input"]["csv"], instances) if "input" in spec else None

        def apply(k):
            for full, ev in events.items():
                while cursors[full] + 1 < len(ev) and ev[cursors[full] + 1][0] <= k:
                    cursors[full] += 1
                name, var = full.split(".", 1)
                instances[name].set(var, ev[cursors[full]][1])
            if table is not None:
                for full, value in table(t0 + k * h, 1e-9 * h).items():
                    name, var = full.split(".", 1)
                    instances[name].set(var, value)

        def exchange():
            for src, dst in connections:
                si, sv = src.split(".", 1)
                di, dv = dst.split(".", 1)
                instances[di].set(dv, instances[si].get(sv))

        apply(0)
        exchange()
        for inst in instances.values():
            inst.fmu.exitInitializationMode()
        names = record or spec.get("record", [])
        rows = []
        for k in range(n + 1):
            t = t0 + k * h
            apply(k)
            exchange()
            row = [t]
            for full in names:
                name, var = full.split(".", 1)
                row.append(instances[name].get(var))
            rows.append(row)
            if k == n:
                break
            for inst in instances.values():
                inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return ["time", *names], rows
    finally:
        for inst in instances.values():
            inst.close()


def csv_input(path, instances):
    """fmpy's input layout as the Rust master reads it: the row in effect at t is the last
    whose time is <= t (a repeated time is a jump, its later row wins); continuous Real
    inputs are interpolated linearly to the next row, the others hold."""
    import csv

    with open(path) as f:
        rows = list(csv.reader(f))
    names = rows[0][1:]
    times = [float(r[0]) for r in rows[1:]]
    values = [[float(x) for x in r[1:]] for r in rows[1:]]
    interpolate = []
    for full in names:
        name, var = full.split(".", 1)
        v = instances[name].vars[var]
        interpolate.append(v.type == "Real" and v.variability == "continuous")

    def at(t, tolerance):
        row = 0
        while row + 1 < len(times) and times[row + 1] <= t + tolerance:
            row += 1
        out = {}
        for c, full in enumerate(names):
            v = values[row][c]
            if interpolate[c] and row + 1 < len(times) and t > times[row]:
                t0, t1 = times[row], times[row + 1]
                v = v + (values[row + 1][c] - v) * (t - t0) / (t1 - t0)
            out[full] = v
        return out

    return at


def scenario_events(system_path, realization):
    """The scenario's three event signals, from a realization in the master's metrics JSON."""
    s = tomllib.loads(pathlib.Path(system_path).read_text())["scenario"]
    return {
        s["setpoint"]: [tuple(e) for e in realization["setpoint"]],
        s["family"]: [(k, f) for k, f, _ in realization["plant"]],
        s["parameter"]: [(k, p) for k, _, p in realization["plant"]],
    }


def assert_matches_rust(system_path, metrics_json, csv_path, code, tolerance=1e-9):
    """Runs the realization that the Rust master recorded in `metrics_json` (its first run)
    through this master with `controller.controllerType = code` and checks every column of
    the Rust master's CSV within `tolerance`. Returns the names and the Rust rows."""
    import csv
    import json

    import numpy as np

    realization = json.loads(pathlib.Path(metrics_json).read_text())["realizations"][0]["realization"]
    with open(csv_path) as f:
        rows = list(csv.reader(f))
    names, rust = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    py_names, py_rows = run(
        system_path,
        overrides={"controller.controllerType": code},
        events=scenario_events(system_path, realization),
    )
    assert names == py_names
    py = np.array(py_rows)
    assert rust.shape == py.shape
    diff = np.abs(rust - py).max(axis=0)
    worst = {n: d for n, d in zip(names, diff) if d > tolerance}
    assert not worst, f"columns differ by more than {tolerance}: {worst}"
    return names, rust
