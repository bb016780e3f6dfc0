"""The SoptdEstimator FMU from outside: fmpy's validation; a loop closed in Python around a
SOPTD process (the two lags' exact solution for a held input, written out here: an
independent reference) under the step
patterns real importers make, the estimate within 2 % of the process in K; bad input (NaN
u or y, a non-positive parameter) refused with a message and without moving the estimate;
fmi2Get/SetFMUstate and serialization continue bit for bit; memory bounded (the serialized
state's size does not grow with the run)."""

import math

import pytest
from fmpy.validation import validate_fmu

from conftest import Slave, fmu_path
from step_patterns import steps

K, L, TAU1, TAU2 = 2.0, 1.3, 3.0, 0.7


def estimator(**reals):
    return Slave(fmu_path("SoptdEstimator"), "estimator").instantiate().initialize(reals=reals)


class Process:
    """K e^{-Ls} / ((tau1 s + 1)(tau2 s + 1)) under a held input: the lags in series solved
    exactly over each piece of the delayed input, the delay as a record of the inputs."""

    def __init__(self):
        self.x = [0.0, 0.0]
        self.inputs = [(-1e9, 0.0)]  # (time from which, value)

    def output(self):
        return self.x[1]

    def copy_state(self):
        return (list(self.x), list(self.inputs))

    def restore(self, state):
        self.x, self.inputs = list(state[0]), list(state[1])

    def advance(self, t, u, h):
        self.inputs.append((t, u))
        points = sorted({t, t + h} | {s + L for s, _ in self.inputs if t < s + L < t + h})
        for a, b in zip(points, points[1:]):
            c = K * [v for s, v in self.inputs if s + L <= a + 1e-12][-1]
            a1, a2 = math.exp(-(b - a) / TAU1), math.exp(-(b - a) / TAU2)
            d = self.x[0] - c
            self.x = [c + d * a1, a2 * self.x[1] + c * (1 - a2) + d * TAU1 / (TAU1 - TAU2) * (a1 - a2)]


def pi_step(e, p, t, h, r, integral):
    """One sample of the PI loop: y measured, u computed, both to the estimator, its step,
    the process advanced under u. Returns the new integral."""
    y = p.output()
    err = r - y
    u = 0.6 * (err + integral / 3.0)
    e.set("u", u)
    e.set("y", y)
    e.fmu.doStep(t, h)  # raises on any status but OK
    p.advance(t, u, h)
    return integral + err * h


def run_loop(pattern, stop=None):
    """A PI loop on the process under the pattern's steps; set-point 1, then 1.5 at 15 s."""
    e = estimator()
    p = Process()
    integral = 0.0
    try:
        for t, h in steps(pattern):
            if stop is not None and t >= stop:
                break
            integral = pi_step(e, p, t, h, 1.0 if t < 15.0 else 1.5, integral)
        return {n: e.get(n) for n in ("K", "L", "tau1", "tau2", "fitError")}, e.fmu.getBoolean([e.vr["identified"]])[0]
    finally:
        e.close()


def test_the_estimator_validates():
    assert validate_fmu(fmu_path("SoptdEstimator")) == []


@pytest.mark.parametrize("pattern", ["a", "a2", "b", "c", "d", "e", "f", "g"])
def test_every_step_pattern_identifies_the_process(pattern):
    model, identified = run_loop(pattern)
    assert all(math.isfinite(v) for v in model.values()), model
    assert identified, f"pattern {pattern}: never identified ({model})"
    assert model["K"] == pytest.approx(K, rel=0.02), model
    assert model["L"] + model["tau1"] + model["tau2"] == pytest.approx(L + TAU1 + TAU2, rel=0.05), model


def test_nan_inputs_are_refused_with_a_message_and_the_estimate_kept():
    e = estimator()
    p = Process()
    try:
        integral = 0.0
        for k in range(400):
            integral = pi_step(e, p, k * 0.05, 0.05, 1.0, integral)
        before = e.fmu.serializeFMUstate(e.fmu.getFMUstate())
        for name in ("u", "y", "r"):
            with pytest.raises(Exception):
                e.set(name, float("nan"))
            assert "NaN" in e.messages.text() or "finite" in e.messages.text(), e.messages.text()
        after = e.fmu.serializeFMUstate(e.fmu.getFMUstate())
        assert bytes(before) == bytes(after)
    finally:
        e.close()


def test_a_bad_parameter_is_refused_with_what_to_fix():
    s = Slave(fmu_path("SoptdEstimator"), "estimator").instantiate()
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        with pytest.raises(Exception):
            s.set("samplePeriod", 0.0)
        assert "samplePeriod = 0" in s.messages.text(), s.messages.text()
    finally:
        s.close()


def test_state_get_set_and_serialization_continue_bit_for_bit_with_bounded_size():
    e = estimator()
    p = Process()
    try:
        integral, sizes, saved = 0.0, [], None
        trace = {}
        for k in range(1200):
            t = k * 0.05
            if k == 600:
                saved = (bytes(e.fmu.serializeFMUstate(e.fmu.getFMUstate())), p.copy_state(), integral)
            integral = pi_step(e, p, t, 0.05, 1.0 if t < 20.0 else 1.4, integral)
            if k >= 600:
                trace[k] = (e.get("K"), e.get("L"), e.get("tau1"))
            if k % 200 == 0:
                sizes.append(len(bytes(e.fmu.serializeFMUstate(e.fmu.getFMUstate()))))
        # Restore at k = 600 from the serialized bytes and run the same inputs again.
        state, integral = saved[0], saved[2]
        p.restore(saved[1])
        e.fmu.setFMUstate(e.fmu.deSerializeFMUstate(state))
        for k in range(600, 1200):
            t = k * 0.05
            integral = pi_step(e, p, t, 0.05, 1.0 if t < 20.0 else 1.4, integral)
            assert (e.get("K"), e.get("L"), e.get("tau1")) == trace[k], k
        # A fixed count of numbers whatever the run's length: the delay history (40 s / 0.05 s
        # + 3), the bank (63 candidates of 22) and some 64 scalars, at most 25 characters each.
        numbers = 803 + 63 * 22 + 64
        assert max(sizes) < 25 * numbers, sizes
    finally:
        e.close()
