"""Runs the closed loop of the two FMUs (P1(3), the scheduled FOPID, r = 1) under one pattern
of communication steps and prints what the controller output did, as JSON. Run as a
separate process by test_step_patterns.py, so that an abort fails one test, not the suite.

    python step_patterns.py PATTERN APPROXIMATION
"""

import json
import math
import random
import sys

from conftest import Slave, fmu_path

STOP = 30.0


def steps(pattern):
    """The (t, h) of each fmi2DoStep."""
    if pattern == "a":  # t = k h
        return [(k * 0.05, 0.05) for k in range(600)]
    if pattern == "a2":
        return [(k * 0.2, 0.2) for k in range(150)]
    if pattern == "b":  # t += h, accumulated, the last step what is left (OMSimulator)
        out, t = [], 0.0
        while t < STOP:
            h = min(0.2, STOP - t)
            out.append((t, h))
            t += h
        return out
    if pattern == "c":  # a last step of 1e-13 s
        out = [(k * 0.05, 0.05) for k in range(599)]
        return out + [(599 * 0.05, 0.05 - 1e-13), (STOP - 1e-13, 1e-13)]
    if pattern == "d":  # a 1e-9 s step in the middle
        out = [(k * 0.05, 0.05) for k in range(300)]
        t = 15.0
        out.append((t, 1e-9))
        t += 1e-9
        for _ in range(300):
            out.append((t, 0.05))
            t += 0.05
        return out
    if pattern == "e":  # a shortened last step (stop 30.03 with h = 0.05: fmpy)
        return [(k * 0.05, 0.05) for k in range(600)] + [(STOP, 0.03)]
    if pattern == "f":  # random steps in [0.01, 0.1]
        rng = random.Random(5)
        out, t = [], 0.0
        while t < STOP:
            h = rng.uniform(0.01, 0.1)
            out.append((t, h))
            t += h
        return out
    if pattern == "g":  # 0.05, then 0.2, then 0.05 again
        out = [(k * 0.05, 0.05) for k in range(200)]
        out += [(10.0 + k * 0.2, 0.2) for k in range(50)]
        return out + [(20.0 + k * 0.05, 0.05) for k in range(200)]
    raise SystemExit(f"unknown pattern {pattern}")


def run(pattern, approximation):
    plant = Slave(fmu_path("TestBenchPlant"), "plant").instantiate()
    plant.initialize(reals={"plantParameter": 3.0}, integers={"family": 1})
    ctrl = Slave(fmu_path("FopidController"), "controller").instantiate()
    soptd = {n: plant.get(n) for n in ("K", "L", "tau1", "tau2")}
    ctrl.initialize(reals={"r": 1.0, **soptd}, integers={"approximation": approximation})
    times, us, tiny = [], [], []
    for t, h in steps(pattern):
        ctrl.set("y", plant.get("y"))
        u = ctrl.get("u")
        plant.set("u", u)
        times.append(t)
        us.append(u)
        plant.fmu.doStep(t, h)  # raises on any status but OK
        ctrl.fmu.doStep(t, h)
        if h < 1e-6:
            ctrl.set("y", plant.get("y"))
            tiny.append(abs(ctrl.get("u") - u))
    ctrl.close()
    plant.close()
    return {
        "times": times,
        "u": us,
        "finite": all(math.isfinite(u) for u in us),
        "max_abs_u": max(abs(u) for u in us),
        "tiny_step_du": tiny,
    }


if __name__ == "__main__":
    print(json.dumps(run(sys.argv[1], int(sys.argv[2]))))
