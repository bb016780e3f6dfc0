"""Every FMU this project ships passes fmpy's validation, and describes itself as documented."""

import math

import pytest
from conftest import Slave
from fmpy import read_model_description
from fmpy.validation import validate_fmu


def test_controller_validates(controller_fmu):
    assert validate_fmu(controller_fmu) == []


def test_plant_validates(plant_fmu):
    assert validate_fmu(plant_fmu) == []


def test_direct_feedthrough_is_declared(controller_fmu, plant_fmu):
    c = read_model_description(controller_fmu)
    u = next(o for o in c.outputs if o.variable.name == "u")
    assert {d.name for d in u.dependencies} >= {"r", "y"}
    p = read_model_description(plant_fmu)
    y = next(o for o in p.outputs if o.variable.name == "y")
    assert y.dependencies == []  # no feedthrough from u: no algebraic loop in the closed loop


# How each FMU is driven in the capability tests: its start values, the input that is varied
# and the output that is read.
DRIVE = {
    "plant": ({"reals": {"plantParameter": 3.0}, "integers": {"family": 1}}, "u", "y"),
    "controller": ({"reals": {"r": 1.0}}, "y", "u"),
}


def capability_flags(path):
    cs = read_model_description(path).coSimulation
    return {
        "canHandleVariableCommunicationStepSize": cs.canHandleVariableCommunicationStepSize,
        "canGetAndSetFMUstate": cs.canGetAndSetFMUstate,
        "canSerializeFMUstate": cs.canSerializeFMUstate,
        "canBeInstantiatedOnlyOncePerProcess": cs.canBeInstantiatedOnlyOncePerProcess,
        "canNotUseMemoryManagementFunctions": cs.canNotUseMemoryManagementFunctions,
        "canRunAsynchronuously": cs.canRunAsynchronuously,
    }


def outputs(slave, steps, drive, t=0.0):
    """Steps `slave` through (h, input value) pairs from t; returns the output after each."""
    _, name_in, name_out = drive
    out = []
    for h, value in steps:
        slave.set(name_in, value)
        slave.fmu.doStep(t, h)  # raises on any status but OK
        t += h
        out.append(slave.get(name_out))
    return out, t


STEPS = [(0.05, 0.3 * k % 1.7) for k in range(40)]
UNEVEN = [(h, 0.5) for h in (0.05, 0.013, 0.2, 1e-7, 0.4, 0.05, 0.137)]


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_each_claimed_capability_does_what_it_says(controller_fmu, plant_fmu, which):
    """The model description's capability flags, each exercised rather than read: variable
    steps, get/set and serialized states that continue bit for bit, several instances at once
    (not only once per process); the memory functions' flag is exercised in test_misuse.py."""
    path = plant_fmu if which == "plant" else controller_fmu
    drive = DRIVE[which]
    assert capability_flags(path) == {
        "canHandleVariableCommunicationStepSize": True,
        "canGetAndSetFMUstate": True,
        "canSerializeFMUstate": True,
        "canBeInstantiatedOnlyOncePerProcess": False,
        "canNotUseMemoryManagementFunctions": True,
        "canRunAsynchronuously": False,
    }
    a = Slave(path, "a").instantiate().initialize(**drive[0])
    b = Slave(path, "b").instantiate().initialize(**drive[0])  # a second instance at once
    # Variable communication steps, tiny ones included: all OK, and time advances.
    ya, t = outputs(a, UNEVEN, drive)
    assert all(math.isfinite(v) for v in ya)
    # get/set state: from a saved state the same inputs give the same outputs, bit for bit.
    saved = a.fmu.getFMUstate()
    first, _ = outputs(a, STEPS, drive, t)
    a.fmu.setFMUstate(saved)
    again, _ = outputs(a, STEPS, drive, t)
    assert again == first
    # Serialized: the bytes restore the state in the other instance, which then continues
    # exactly as the first did.
    blob = a.fmu.serializeFMUstate(saved)
    state_b = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(state_b)
    continued, _ = outputs(b, STEPS, drive, t)
    assert continued == first
    # The two instances are independent: b's run did not move a.
    a.fmu.setFMUstate(saved)
    assert outputs(a, STEPS[:5], drive, t)[0] == first[:5]
    for s, st in ((a, saved), (b, state_b)):
        s.fmu.freeFMUstate(st)
    a.close()
    b.close()
