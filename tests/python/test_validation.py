"""Every FMU this project ships passes fmpy's validation, and describes itself as documented."""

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


def test_capabilities(controller_fmu, plant_fmu):
    for path in (controller_fmu, plant_fmu):
        cs = read_model_description(path).coSimulation
        assert cs.canHandleVariableCommunicationStepSize
        assert cs.canGetAndSetFMUstate
        assert cs.canSerializeFMUstate
