"""Misuse from Python: each call gets an error status and a log message, and the process lives."""

import math
import shutil

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation

from conftest import Slave


def test_step_before_initialization(plant_fmu):
    s = Slave(plant_fmu).instantiate()
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, 0.1)
    assert "fmi2DoStep: not allowed in state Instantiated" in s.messages.text()
    s.initialize()
    s.fmu.doStep(0.0, 0.1)  # the instance is still usable
    s.close()


def test_unknown_value_references(controller_fmu):
    s = Slave(controller_fmu).instantiate().initialize()
    with pytest.raises(FMICallException):
        s.fmu.getReal([999])
    with pytest.raises(FMICallException):
        s.fmu.setInteger([12345], [1])
    assert "no Real variable with value reference 999" in s.messages.text()
    s.close()


def test_nan_and_infinite_inputs(controller_fmu):
    s = Slave(controller_fmu).instantiate().initialize()
    s.set("y", 0.25)
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(FMICallException):
            s.set("y", bad)
    assert s.get("y") == 0.25  # a rejected call changes nothing
    assert "not finite" in s.messages.text()
    s.fmu.doStep(0.0, 0.05)
    s.close()


def test_bad_steps_and_times(plant_fmu):
    s = Slave(plant_fmu).instantiate().initialize()
    for t, h in ((0.0, 0.0), (0.0, -0.1), (0.5, 0.1), (0.0, math.nan)):
        with pytest.raises(FMICallException):
            s.fmu.doStep(t, h)
    text = s.messages.text()
    assert "communicationStepSize must be > 0" in text and "does not match the FMU's time" in text
    s.fmu.doStep(0.0, 0.1)
    s.close()


def test_setting_an_output_or_a_fixed_parameter_after_initialization(controller_fmu):
    s = Slave(controller_fmu).instantiate().initialize()
    with pytest.raises(FMICallException):
        s.set("u", 1.0)
    with pytest.raises(FMICallException):
        s.set("wLow", 0.1)
    assert "cannot be set in state StepComplete" in s.messages.text()
    s.close()


def test_wrong_guid(plant_fmu):
    s = Slave(plant_fmu)
    s.fmu.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()
    assert "does not match this FMU's" in s.messages.text()


def raw_instantiate(slave, location):
    f = slave.fmu
    return f.fmi2Instantiate(b"raw", fmi2CoSimulation, f.guid.encode(), location, slave.messages.callbacks, 0, 0)


def test_bad_resource_locations(controller_fmu):
    s = Slave(controller_fmu)
    for location in (b"http://example.org/resources", b"file:///no/such/dir", b"file:///tmp/%zz", None):
        assert raw_instantiate(s, location) is None
    text = s.messages.text()
    assert "not a local file URI" in text and "cannot read /no/such/dir/rbf.json" in text
    assert "bad percent escape" in text and "no resource location" in text


def test_corrupt_resource(controller_fmu, tmp_path):
    s = Slave(controller_fmu)
    (tmp_path / "rbf.json").write_text("{ not json")
    assert raw_instantiate(s, tmp_path.as_uri().encode()) is None
    assert "not a valid rbf.json" in s.messages.text()


def test_freeing_twice_and_use_after_free_are_guarded(plant_fmu):
    s = Slave(plant_fmu).instantiate().initialize()
    c = s.fmu.component
    s.fmu.fmi2FreeInstance(c)
    s.fmu.fmi2FreeInstance(c)  # second free: ignored
    with pytest.raises(FMICallException):
        s.fmu.fmi2DoStep(c, 0.0, 0.1, 1)
    shutil.rmtree(s.dir, ignore_errors=True)


def test_fmu_state_round_trip(plant_fmu):
    s = Slave(plant_fmu).instantiate().initialize(integers={"family": 0}, reals={"soptd_L": 0.33})
    s.set("u", 1.0)
    for k in range(7):
        s.fmu.doStep(k * 0.1, 0.1)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    first = []
    for k in range(7, 20):
        s.fmu.doStep(k * 0.1, 0.1)
        first.append(s.get("y"))
    restored = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUstate(restored)
    again = []
    for k in range(7, 20):
        s.fmu.doStep(k * 0.1, 0.1)
        again.append(s.get("y"))
    assert first == again  # bit-identical continuation
    s.fmu.freeFMUstate(state)
    s.fmu.freeFMUstate(restored)
    s.close()


def test_an_fmu_state_is_not_an_instance(plant_fmu):
    """A state pointer where a component belongs (and the reverse) is refused, not used."""
    s = Slave(plant_fmu).instantiate().initialize()
    state = s.fmu.getFMUstate()
    status = s.fmu.dll.fmi2DoStep(state, 0.0, 0.1, 1)
    assert status == 3  # fmi2Error
    with pytest.raises(FMICallException):
        s.fmu.setFMUstate(s.fmu.component)
    s.fmu.freeFMUstate(state)
    s.fmu.doStep(0.0, 0.1)  # the instance is still usable
    s.close()


def instantiate_without(fmu_path, missing):
    """fmi2Instantiate with the callbacks struct (or one of its functions, or both memory
    functions) NULL; returns (the component or None, the slave)."""
    import pathlib

    s = Slave(fmu_path)
    cb = s.messages.callbacks
    for name in {"memory": ["allocateMemory", "freeMemory"]}.get(missing, [missing]):
        if missing != "struct":
            setattr(cb, name, type(getattr(cb, name))())  # a NULL function pointer
    location = pathlib.Path(s.dir, "resources").as_uri().encode()
    f = s.fmu
    c = f.fmi2Instantiate(b"x", fmi2CoSimulation, f.guid.encode(), location, None if missing == "struct" else cb, 0, 0)
    return c, s


@pytest.mark.parametrize("missing", ["struct", "logger"])
def test_instantiate_refuses_missing_callbacks(controller_fmu, missing):
    """FMI 2.0 (2.1.5) requires the callbacks struct and its logger."""
    c, s = instantiate_without(controller_fmu, missing)
    assert c is None, missing
    shutil.rmtree(s.dir, ignore_errors=True)


@pytest.mark.parametrize("missing", ["allocateMemory", "freeMemory", "memory"])
def test_instantiate_accepts_null_memory_functions(controller_fmu, plant_fmu, missing):
    """With canNotUseMemoryManagementFunctions = true, FMI 2.0 (2.1.5) lets the importer pass
    NULL memory functions ("a void pointer can be provided"), as fmusim 0.8 does: the FMU
    instantiates and steps as with them."""
    for path in (controller_fmu, plant_fmu):
        c, s = instantiate_without(path, missing)
        assert c is not None, (path, missing, s.messages.text())
        f = s.fmu
        f.component = c
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        for k in range(10):
            f.doStep(0.1 * k, 0.1)
        f.terminate()
        f.freeInstance()
        shutil.rmtree(s.dir, ignore_errors=True)
