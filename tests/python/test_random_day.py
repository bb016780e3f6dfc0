"""The nonlinear heater under 50 seeded random operating days (examples/water-heater-nonlinear/
random.toml): the best fixed PID, the scheduled PID and the scheduled FOPID on the same
realizations. No loop diverges, u stays within the element's 0-36 kW in every run, the fixed
PID is the one `fopid design` reports, and the shipped table and figures are current."""

import csv
import json
import subprocess
import tomllib

import pytest

from conftest import FOPID, ROOT, designed_water_heater, fmu_path

SYSTEM = ROOT / "examples" / "water-heater-nonlinear" / "random.toml"
SHIPPED = ROOT / "examples" / "water-heater-nonlinear" / "results"
RUNS = 50


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    fmu_path("WaterHeater")
    designed_water_heater()
    out = tmp_path_factory.mktemp("random")
    p = subprocess.run([str(FOPID), "simulate", SYSTEM, "--compare", "fixed-pid,pid,fopid", "--runs", str(RUNS),
                        "--out", out, "-q"], capture_output=True, text=True)
    return out, p


def table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_no_loop_diverges_and_u_stays_within_the_element(study):
    out, p = study
    assert p.returncode == 0, p.stdout + p.stderr
    assert "no loop diverged (50 realizations, 150 runs)" in p.stdout, p.stdout
    rows = table(out / "random-process.csv")
    assert len(rows) == 3 * RUNS
    assert {r["controller"] for r in rows} == {"fixed-pid", "pid", "fopid"}
    for r in rows:
        assert r["diverged"] == "false", r
        assert 0.0 <= float(r["u_min"]) and float(r["u_max"]) <= 36.0, r
        # Every realization moves the flow, the set-point and the inlet temperature.
        assert int(r["moves"]) >= 5 and int(r["setpoint_changes"]) >= 2 and int(r["disturbances"]) >= 2, r
    # The flow covers the example's whole range over the realizations.
    metrics = json.loads((out / "random-metrics.json").read_text())
    flows = [v for r in metrics["realizations"] for _, v in r["process_realization"]["operating_point"]["knots"]]
    assert min(flows) < 0.055 and max(flows) > 0.29, (min(flows), max(flows))


def test_the_fixed_pid_is_the_designs(study):
    """random.toml's [compare.fixed-pid] gains are report.json's `fixed_pid`, and the fixed run
    really ran them (its recorded Kp)."""
    out, _ = study
    report = json.loads((designed_water_heater() / "report.json").read_text())["design"]["fixed_pid"]
    fixed = tomllib.loads(SYSTEM.read_text())["compare"]["fixed-pid"]
    for name in ("Kp", "Ki", "Kd"):
        assert fixed[f"controller.fixed_{name}"] == report[name], name
    assert report["meets_requirements"]
    with open(out / "random-fixed-pid.csv") as f:
        kp = {float(r["controller.Kp"]) for r in csv.DictReader(f)}
    assert kp == {report["Kp"]}


def test_the_summary_reports_the_comparison_with_the_fixed_pid(study):
    out, p = study
    assert "against the best fixed PID over 50 realization(s)" in p.stdout
    assert "smallest ITAE in 50 realization(s): fixed-pid" in p.stdout
    metrics = json.loads((out / "random-metrics.json").read_text())
    dist = {(d["controller"], d["metric"]): d for d in metrics["versus_fixed"]}
    for c in ("pid", "fopid"):
        d = dist[(c, "itae")]
        assert d["runs"] == RUNS and d["min"] <= d["median"] <= d["max"]
    wins = dict((c, n) for c, n in metrics["smallest_itae_in"])
    assert sum(wins.values()) == RUNS


def test_the_shipped_results_are_what_simulate_writes(study):
    out, _ = study
    for name in ("random-process.csv", "random-process.svg", "random.svg"):
        assert (out / name).read_bytes() == (SHIPPED / name).read_bytes(), (
            f"examples/water-heater-nonlinear/results/{name} is stale: run `bash tools/bless.sh`"
        )


def knot_value(knots, t):
    """A signal of the realization at t: linear between knots, at a repeated time (a step)
    the later value; written apart from the Rust generator, from its documented rule."""
    import bisect

    times = [k[0] for k in knots]
    i = bisect.bisect_right(times, t)
    if i == 0:
        return knots[0][1]
    if i == len(knots):
        return knots[-1][1]
    (t0, v0), (t1, v1) = knots[i - 1], knots[i]
    return v1 if t1 <= t0 else v0 + (v1 - v0) * (t - t0) / (t1 - t0)


@pytest.mark.parametrize("controller", ["fixed-pid", "pid", "fopid"])
def test_the_fmpy_loop_gives_the_masters_trajectories(study, controller):
    """The first realization (seed 1) replayed by the fmpy master from the knots in the
    metrics JSON, each signal sampled at every communication point: every recorded column
    within 1e-9 of the Rust master's, for each of the three controllers."""
    import master_loop
    import numpy as np

    out, _ = study
    spec = tomllib.loads(SYSTEM.read_text())
    metrics = json.loads((out / "random-metrics.json").read_text())
    real = metrics["realizations"][0]["process_realization"]
    assert real["seed"] == spec["process-scenario"]["seed"]
    h, stop = spec["experiment"]["step"], spec["experiment"]["stop"]
    n = round(stop / h)
    events = {}
    for signal in [real["setpoint"], real["operating_point"], *real["disturbance"]]:
        values = [(k, knot_value(signal["knots"], k * h)) for k in range(n + 1)]
        for target in signal["targets"]:
            events[target] = values
    overrides = {spec["compare"]["variable"]: spec["compare"]["fopid" if controller == "fopid" else "pid"]}
    if controller == "fixed-pid":
        overrides.update(spec["compare"]["fixed-pid"])
    names, py_rows = master_loop.run(SYSTEM, overrides=overrides, events=events)
    with open(out / f"random-{controller}.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == names
    rust = np.array([[float(x) for x in r] for r in rows[1:]])
    py = np.array(py_rows)
    assert rust.shape == py.shape
    diff = np.abs(rust - py).max(axis=0)
    worst = {name: d for name, d in zip(names, diff) if d > 1e-9}
    assert not worst, worst


@pytest.mark.parametrize("edit,message", [
    (('targets = ["heater.q", "controller.w"]', 'targets = ["heater.q", "controller.u"]'), "is not a Real input"),
    (('targets = ["heater.T_in"]', 'targets = ["heater.q"]'), "is the target of two signals"),
    (('targets = ["heater.T_in"]', 'targets = ["heater.Tin"]'), "did you mean"),
    (('range = [0.05, 0.3]', 'range = [0.0, 0.3]'), "log = true needs a positive range"),
    (('"controller.fixed_Kd" = 0.7401861117150301', '"controller.fixed_Kd" = true'), "[compare.fixed-pid]"),
])
def test_a_bad_process_scenario_says_what_to_fix(tmp_path, edit, message):
    old, new = edit
    text = SYSTEM.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1).replace('"../', f'"{SYSTEM.parent.parent}/'))
    p = subprocess.run([str(FOPID), "simulate", bad, "--compare", "fixed-pid,pid,fopid", "--out", tmp_path / "o", "-q"],
                       capture_output=True, text=True)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert message in p.stderr, p.stderr
    assert not (tmp_path / "o").exists()
