"""The water-heater example's controller on the nonlinear heater (examples/water-heater-
nonlinear/): the loop closed on the measured outlet temperature, the schedule following the
measured flow (schedulingSource = 1), the element limited to 0-36 kW. The Rust master and an
fmpy loop give the same trajectories; nothing physically impossible happens; the scheduled
parameters follow the flow."""

import csv
import json
import subprocess

import numpy as np
import pytest

import master_loop
from conftest import FOPID, ROOT, designed_water_heater, fmu_path

SYSTEM = ROOT / "examples" / "water-heater-nonlinear" / "nonlinear.toml"


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    fmu_path("WaterHeater")
    designed_water_heater()
    out = tmp_path_factory.mktemp("nonlinear")
    p = subprocess.run([str(FOPID), "simulate", SYSTEM, "--compare", "pid,fopid", "--out", out, "-q"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out


def rows(path):
    with open(path) as f:
        r = list(csv.reader(f))
    return r[0], np.array([[float(x) for x in row] for row in r[1:]])


@pytest.mark.parametrize("controller,code", [("pid", 0), ("fopid", 1)])
def test_the_fmpy_loop_gives_the_masters_trajectories(simulated, controller, code):
    names, rust = rows(simulated / f"nonlinear-{controller}.csv")
    py_names, py_rows = master_loop.run(SYSTEM, overrides={"controller.controllerType": code})
    assert names == py_names
    py = np.array(py_rows)
    assert rust.shape == py.shape
    diff = np.abs(rust - py).max(axis=0)
    worst = {n: d for n, d in zip(names, diff) if d > 1e-9}
    assert not worst, worst


@pytest.mark.parametrize("controller", ["pid", "fopid"])
def test_nothing_physically_impossible_happens(simulated, controller):
    names, r = rows(simulated / f"nonlinear-{controller}.csv")
    col = {n: r[:, i] for i, n in enumerate(names)}
    # The element's power stays within its limits, and is what the controller asked.
    assert col["controller.u"].min() >= 0.0 and col["controller.u"].max() <= 36.0
    assert np.allclose(col["heater.P_applied"], col["controller.u"])
    # Temperatures are finite, liquid, and never jump: the largest change in one 0.05 s
    # sample, flow steps included, is a fraction of a degree.
    T = col["heater.T"]
    assert np.isfinite(T).all() and 9.9 < T.min() and T.max() < 100.0
    assert np.abs(np.diff(T)).max() < 0.5, np.abs(np.diff(T)).max()
    # The schedule followed the measured flow: inside the design's range, no fallback.
    assert col["controller.inDomain"].min() == 1.0 and col["controller.fallback"].max() == 0.0
    kp = col["controller.Kp"]
    low, high = col["controller.w"] < 0.06, col["controller.w"] > 0.29
    assert kp[high].min() > 3 * kp[low].max(), "Kp grows with the flow (the gain falls as 1/q)"
    metrics = json.loads((simulated / "nonlinear-metrics.json").read_text())
    assert not any(run["metrics"]["whole"]["diverged"] for run in metrics["realizations"][0]["runs"])
    assert metrics["units"]["heater.T"] == "degC" and metrics["units"]["controller.u"] == "kW"


def test_the_shipped_results_are_what_simulate_writes(simulated):
    """examples/water-heater-nonlinear/results/ (tools/bless.sh writes it): the figure byte
    for byte, the metrics but for the paths."""
    shipped = ROOT / "examples" / "water-heater-nonlinear" / "results"
    assert (simulated / "nonlinear.svg").read_bytes() == (shipped / "nonlinear.svg").read_bytes(), (
        "examples/water-heater-nonlinear/results/nonlinear.svg is stale: run `bash tools/bless.sh`"
    )
    now, then = (json.loads((d / "nonlinear-metrics.json").read_text()) for d in (simulated, shipped))
    for m in (now, then):
        m.pop("files")
        m.pop("system")
    assert now == then, "examples/water-heater-nonlinear/results/nonlinear-metrics.json is stale: run `bash tools/bless.sh`"
