"""The paper's scenario scheduled by identification (scenarios/paper-identified.toml: the
SoptdEstimator between the loop's u and y and the controller's model inputs, the plant's own
model unconnected). One realization that the 100-seed measurement (identified_runs.py, figures
in the README) found healthy: both controllers' runs end with exit status 0 (no divergence
flagged) and at every segment's end the identified K is within 10 % of eq. 1's reduction of
the process then running. The 100-seed figures are reported in the README ("Identified
scheduling, measured"), not asserted, and not repeated here (copies went stale)."""

import csv
import subprocess
import tomllib

from conftest import DIST, FOPID, ROOT, designed_water_heater, fmu_path


def test_one_identified_realization_runs_and_identifies_k(tmp_path):
    fmu_path("SoptdEstimator")
    text = (ROOT / "scenarios" / "paper-identified.toml").read_text().replace('"../dist/', f'"{DIST}/')
    system = tmp_path / "paper-identified.toml"
    system.write_text(text)
    p = subprocess.run([str(FOPID), "simulate", system, "--compare", "pid,fopid", "--seed", "3", "--out",
                        tmp_path, "-q"], capture_output=True, text=True)
    assert p.returncode == 0, (p.stdout[-2000:], p.stderr[-2000:])
    for c in ("pid", "fopid"):
        with open(tmp_path / f"paper-identified-{c}.csv") as f:
            rows = list(csv.DictReader(f))
        # The master hands the set-point to the estimator too ([scenario] setpoint_also).
        assert all(r["estimator.r"] == r["controller.r"] for r in rows)
        ends = [k - 1 for k in range(1, len(rows)) if rows[k]["controller.r"] != rows[k - 1]["controller.r"]]
        ends.append(len(rows) - 1)
        assert len(ends) >= 5
        for k in ends:
            plant, estimate = float(rows[k]["plant.K"]), float(rows[k]["estimator.K"])
            assert abs(estimate / plant - 1) < 0.10, (c, rows[k]["time"], plant, estimate)


def test_the_nonlinear_heater_scheduled_by_identification_runs_within_its_limits(tmp_path):
    """examples/water-heater-nonlinear/identified.toml: the heater's controller scheduled on
    the SoptdEstimator's model instead of the measured flow. What holds (the README reports
    the rest: no fit after the cold start's is valid on this profile, the flow's moves being
    disturbances the estimator cannot see): both runs end with exit status 0, u stays in the
    element's 0-36 kW, and the model handed to the controller stays physical; the cold start
    from rest (startAtRest) is identified within 40 s, K and the residence time within 5 % of
    the design's model at the start's flow, the estimator's initial model (q = 0.1 L/s: K
    2.383, L 4.79, tau 5.38 and 3.27 s; not told the rest, the estimator fits nothing then).
    The FOPID's start is published at rest (31.9 s: its run of agreeing estimates is cut at
    25 s, the gate shuts at 29 s); were an estimate not judged at rest, it would never be."""
    fmu_path("SoptdEstimator")
    fmu_path("WaterHeater")
    designed_water_heater()
    system = ROOT / "examples" / "water-heater-nonlinear" / "identified.toml"
    design = next(f["start"] for f in tomllib.loads(system.read_text())["fmu"] if f["name"] == "estimator")
    p = subprocess.run([str(FOPID), "simulate", system, "--compare", "pid,fopid", "--out", tmp_path, "-q"],
                       capture_output=True, text=True)
    assert p.returncode == 0, (p.stdout[-2000:], p.stderr[-2000:])
    for c in ("pid", "fopid"):
        with open(tmp_path / f"identified-{c}.csv") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) > 15_000
        for r in rows:
            assert -1e-9 <= float(r["controller.u"]) <= 36.0 + 1e-9, r
            assert float(r["estimator.K"]) > 0 and float(r["estimator.L"]) >= 0, r
        first = next(r for r in rows if float(r["estimator.valid"]) > 0.5)
        assert float(first["time"]) < 40.0, first
        k = float(first["estimator.K"])
        residence = sum(float(first[f"estimator.{n}"]) for n in ("L", "tau1", "tau2"))
        assert abs(k / design["K0"] - 1) < 0.05, first
        assert abs(residence / (design["L0"] + design["tau1_0"] + design["tau2_0"]) - 1) < 0.05, first
