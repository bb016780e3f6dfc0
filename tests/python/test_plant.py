"""The plant FMU alone under fmpy.simulate_fmu with an input CSV, against exact responses."""

import math

import numpy as np
from fmpy import simulate_fmu
from fmpy.util import read_csv, write_csv


def constant_input(tmp_path, name, value, stop):
    signal = np.array([(0.0, value), (stop, value)], dtype=[("time", np.float64), (name, np.float64)])
    path = tmp_path / "input.csv"
    write_csv(str(path), signal)
    return read_csv(str(path))


def test_p1_n3_step_response_is_exact(plant_fmu, tmp_path):
    stop, h = 10.0, 0.05
    result = simulate_fmu(
        plant_fmu,
        stop_time=stop,
        output_interval=h,
        start_values={"family": 1, "plantParameter": 3.0},
        input=constant_input(tmp_path, "u", 1.0, stop),
        output=["y"],
    )
    exact = [1 - math.exp(-t) * (1 + t + t * t / 2) for t in result["time"]]
    assert len(result) == 201
    assert np.max(np.abs(result["y"] - exact)) < 1e-9


def test_soptd_with_fractional_delay_is_exact(plant_fmu, tmp_path):
    k, delay, t1, t2 = 1.3, 0.737, 2.0, 0.5  # delay is not a multiple of the step
    stop, h = 12.0, 0.05
    result = simulate_fmu(
        plant_fmu,
        stop_time=stop,
        output_interval=h,
        start_values={"family": 0, "soptd_K": k, "soptd_L": delay, "soptd_tau1": t1, "soptd_tau2": t2},
        input=constant_input(tmp_path, "u", 1.0, stop),
        output=["y", "K", "L"],
    )

    def exact(t):
        s = t - delay
        if s <= 0:
            return 0.0
        return k * (1 - (t1 * math.exp(-s / t1) - t2 * math.exp(-s / t2)) / (t1 - t2))

    assert np.max(np.abs(result["y"] - [exact(t) for t in result["time"]])) < 1e-9
    assert result["K"][0] == k and result["L"][0] == delay


def test_reduced_outputs_are_the_shipped_table(plant_fmu):
    import json
    import pathlib

    table = json.loads((pathlib.Path(__file__).resolve().parents[2] / "data" / "reduced.json").read_text())
    entry = next(e for e in table if e["family"] == 2 and e["parameter"] == 0.4)
    result = simulate_fmu(plant_fmu, stop_time=0.1, output_interval=0.05, start_values={"family": 2, "plantParameter": 0.4}, output=["K", "L", "tau1", "tau2"])
    for name in ("K", "L", "tau1", "tau2"):
        assert result[name][-1] == entry[name]
