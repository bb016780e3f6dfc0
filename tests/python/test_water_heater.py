"""The WaterHeater FMU from outside: fmpy's validation, the physics' steady state and delay
against hand-computed values, the step patterns real importers make (every call OK, the
same temperatures wherever two patterns reach the same time under the same held inputs),
the power limited to the element and bad input refused with a message."""

import math

import pytest
from fmpy.validation import validate_fmu

from conftest import Slave, fmu_path
from step_patterns import steps

RHO_CP = 4.186


def heater(**reals):
    return Slave(fmu_path("WaterHeater"), "heater").instantiate().initialize(reals=reals)


def test_the_heater_validates():
    assert validate_fmu(fmu_path("WaterHeater")) == []


@pytest.mark.parametrize("q", [0.05, 0.1, 0.3])
def test_it_starts_at_steady_state_with_the_pipes_delay(q):
    h = heater(P=10.0, q=q, T_in=15.0)
    try:
        assert h.get("T") == pytest.approx(15.0 + 10.0 / (RHO_CP * q), rel=1e-12)
        assert h.get("delay") == pytest.approx(0.4 / q, rel=1e-9)
        for k in range(100):
            h.fmu.doStep(k * 0.05, 0.05)
        assert h.get("T") == pytest.approx(15.0 + 10.0 / (RHO_CP * q), rel=1e-12)
    finally:
        h.close()


def inputs_at(t):
    """Inputs that change only at whole seconds: power and flow steps, an inlet change."""
    s = math.floor(t + 1e-9)
    return {
        "P": [8.0, 30.0, -5.0, 50.0, 12.0][s % 5],  # -5 and 50 lie outside [0, 36]
        "q": [0.05, 0.12, 0.3, 0.08][(s // 3) % 4],
        "T_in": 15.0 if s < 12 else 10.0,
    }


def run_pattern(pattern):
    h = heater(P=8.0, q=0.05, T_in=15.0)
    out = {}
    try:
        for t, step in steps(pattern):
            for name, v in inputs_at(t).items():
                h.set(name, v)
            h.fmu.doStep(t, step)  # raises on any status but OK
            out[round(t + step, 6)] = h.get("T")
            assert 0.0 <= h.get("P_applied") <= 36.0
    finally:
        h.close()
    return out


PATTERNS = ["a", "a2", "b", "c", "d", "e", "f", "g"]


@pytest.mark.parametrize("pattern", PATTERNS)
def test_every_step_pattern_runs_and_stays_physical(pattern):
    temps = run_pattern(pattern)
    assert all(math.isfinite(v) for v in temps.values())
    # Between the inlet's 10 degC and the hottest steady state the inputs allow.
    assert all(9.9 < v < 15.0 + 36.0 / (RHO_CP * 0.05) for v in temps.values())


@pytest.mark.parametrize("pattern", ["a2", "b", "c", "e", "g"])
def test_patterns_on_the_input_grid_agree_where_they_meet(pattern):
    """The inputs change at whole seconds, so every pattern whose points include the whole
    seconds holds the same inputs: at each time two patterns share, the same temperature
    (up to the pipe's cell interpolation, placed differently by different sub-steps)."""
    a, other = run_pattern("a"), run_pattern(pattern)
    shared = [t for t in other if t in a]
    assert len(shared) > 20, "the patterns meet often enough to compare"
    worst = max(abs(a[t] - other[t]) for t in shared)
    assert worst < 1e-4, worst


def test_the_power_is_limited_and_a_negative_flow_refused():
    h = heater(P=100.0, q=0.1, T_in=15.0)
    try:
        assert h.get("P_applied") == 36.0
        assert h.get("T") == pytest.approx(15.0 + 36.0 / (RHO_CP * 0.1))
        with pytest.raises(Exception):
            h.set("q", -0.1)
        assert "flow must be >= 0" in h.messages.text(), h.messages.text()
    finally:
        h.close()
