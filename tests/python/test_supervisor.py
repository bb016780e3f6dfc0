"""The controller FMU's hierarchical supervisor from outside: SOPTD inputs far outside the
scheduling map's domain are flagged, the robust fallback keeps the loop stable, and the
warning is logged once per episode."""

import math

from conftest import Slave

FMI2_WARNING = 1
FAR = {"K": 5.0, "L": 100.0, "tau1": 0.001, "tau2": 0.0}


def warnings(s):
    return [m for status, _, m in s.messages.records if status == FMI2_WARNING]


def test_far_outside_the_domain_falls_back_stably_and_warns_once(plant_fmu, controller_fmu):
    h = 0.05
    plant = Slave(plant_fmu, "plant").instantiate()
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    plant.fmu.setInteger([plant.vr["family"]], [0])
    for name, v in FAR.items():
        plant.set(f"soptd_{name}", v)
    plant.fmu.exitInitializationMode()
    ctrl = Slave(controller_fmu, "controller", logging_on=True).instantiate()
    ctrl.initialize(reals={"r": 1.0, **FAR})
    fb = ctrl.vr["fallback"]
    dom = ctrl.vr["inDomain"]
    assert ctrl.fmu.getBoolean([fb])[0] and not ctrl.fmu.getBoolean([dom])[0]
    ms = ctrl.get("Ms")
    assert 1.0 <= ms <= 2.5, ms
    peak = 0.0
    steps = int(2000 / h)
    for k in range(steps):
        t = k * h
        y = plant.get("y")
        ctrl.set("y", y)
        # A master sets the supervisor's inputs every step; unchanged values are no new episode.
        for name, v in FAR.items():
            ctrl.set(name, v * (1.0 + 1e-3 * (k >= steps // 2)))
        u = ctrl.get("u")
        assert math.isfinite(u)
        plant.set("u", u)
        peak = max(peak, abs(y))
        ctrl.fmu.doStep(t, h)
        plant.fmu.doStep(t, h)
    assert abs(1.0 - plant.get("y")) < 0.02, plant.get("y")
    assert peak < 1.5, peak
    assert ctrl.fmu.getBoolean([fb])[0]
    w = warnings(ctrl)
    assert len(w) == 1, w
    assert "outside the training domain" in w[0] and "SIMC" in w[0]
    # Back inside the domain (P1(3)'s SOPTD model): the network is in force again; out again:
    # a new episode, a second warning.
    for name, v in {"K": 1.0032, "L": 0.455, "tau1": 1.3201, "tau2": 1.3201}.items():
        ctrl.set(name, v)
    assert not ctrl.fmu.getBoolean([fb])[0] and ctrl.fmu.getBoolean([dom])[0]
    for name, v in FAR.items():
        ctrl.set(name, v)
    ctrl.get("u")
    assert len(warnings(ctrl)) == 2
    ctrl.close()
    plant.close()


def test_unschedulable_inputs_keep_the_parameters_in_force(controller_fmu):
    ctrl = Slave(controller_fmu, logging_on=True).instantiate()
    ctrl.initialize(reals={"r": 1.0, "K": 1.0032, "L": 0.455, "tau1": 1.3201, "tau2": 1.3201})
    before = [ctrl.get(n) for n in ("Kp", "Ki", "Kd", "lambda", "mu")]
    ctrl.set("L", -1.0)  # a negative delay: nothing to schedule from
    after = [ctrl.get(n) for n in ("Kp", "Ki", "Kd", "lambda", "mu")]
    assert after == before
    assert ctrl.fmu.getBoolean([ctrl.vr["fallback"]])[0]
    w = warnings(ctrl)
    assert len(w) == 1 and "cannot be scheduled" in w[0], w
    ctrl.close()


def test_a_negative_gain_gets_the_fallback_of_the_right_sign(controller_fmu):
    # The process acts against the controller's action (reverse acting by default): the
    # networks' positive gains would be positive feedback, the SIMC fallback of the model
    # itself has negative gains, flagged.
    ctrl = Slave(controller_fmu, logging_on=True).instantiate()
    ctrl.initialize(reals={"r": 1.0, "K": 1.0032, "L": 0.455, "tau1": 1.3201, "tau2": 1.3201})
    ctrl.set("K", -2.0)
    gains = [ctrl.get(n) for n in ("Kp", "Ki", "Kd")]
    assert all(g < 0 for g in gains), gains
    assert ctrl.fmu.getBoolean([ctrl.vr["fallback"]])[0]
    w = warnings(ctrl)
    assert len(w) == 1 and "negative" in w[0] and "action = -1" in w[0], w
    ctrl.close()
