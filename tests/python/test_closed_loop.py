"""The two FMUs in closed loop, driven by fmpy's FMU2Slave in the master's order, reproduce
the J that `fopid evaluate` reports for the same controller and step."""

import pytest

from conftest import Slave, fopid_json


def run_loop(plant_fmu, controller_fmu, report, controller_type, scheduling, fixed=None):
    m, h = report["soptd"], report["h"]
    steps = round(report["horizon"] / h)
    plant = Slave(plant_fmu, "plant").instantiate()
    plant.initialize(
        integers={"family": 0},
        reals={"soptd_K": m["K"], "soptd_L": m["L"], "soptd_tau1": m["tau1"], "soptd_tau2": m["tau2"]},
    )
    ctrl = Slave(controller_fmu, "controller").instantiate()
    reals = {"sampleStep": h, **(fixed or {})}
    ctrl.initialize(reals=reals, integers={"controllerType": controller_type}, booleans={"scheduling": scheduling})
    j = 0.0
    try:
        for k in range(steps):
            t = k * h
            y = plant.get("y")
            ctrl.set("y", y)
            ctrl.set("r", 1.0)
            for name in ("K", "L", "tau1", "tau2"):
                ctrl.set(name, plant.get(name))
            u = ctrl.get("u")
            e = 1.0 - y
            j += h * (t * abs(e) + u * u)
            plant.set("u", u)
            plant.fmu.doStep(t, h)
            ctrl.fmu.doStep(t, h)
    finally:
        plant.close()
        ctrl.close()
    return j


@pytest.mark.parametrize("plant", ["P2:0.35", "P1:7", "P4:0.65"])
def test_rbf_fopid_loop_reproduces_evaluate(plant_fmu, controller_fmu, plant):
    report = fopid_json("evaluate", "--plant", plant, "--controller", "rbf-fopid")
    j = run_loop(plant_fmu, controller_fmu, report, controller_type=1, scheduling=True)
    assert abs(j - report["J"]) < 1e-9, (j, report["J"])


def test_rbf_pid_loop_reproduces_evaluate(plant_fmu, controller_fmu):
    report = fopid_json("evaluate", "--plant", "P3:0.3", "--controller", "rbf-pid")
    j = run_loop(plant_fmu, controller_fmu, report, controller_type=0, scheduling=True)
    assert abs(j - report["J"]) < 1e-9, (j, report["J"])


def test_fixed_fopid_loop_reproduces_evaluate(plant_fmu, controller_fmu):
    p = [0.7, 0.4, 0.25, 0.95, 0.55]
    report = fopid_json("evaluate", "--plant", "P2:0.6", "--controller", ",".join(map(str, p)))
    fixed = dict(zip(["fixed_Kp", "fixed_Ki", "fixed_Kd", "fixed_lambda", "fixed_mu"], p))
    j = run_loop(plant_fmu, controller_fmu, report, controller_type=1, scheduling=False, fixed=fixed)
    assert abs(j - report["J"]) < 1e-9, (j, report["J"])
