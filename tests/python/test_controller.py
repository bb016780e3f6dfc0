"""The controller FMU alone: its response to a given error signal equals the library's."""

import numpy as np
from fmpy import simulate_fmu
from fmpy.util import read_csv, write_csv

from conftest import fopid

PARAMS = dict(fixed_Kp=0.9, fixed_Ki=0.45, fixed_Kd=0.3, fixed_lambda=0.93, fixed_mu=0.61)


def error_signal(h, n):
    # Held over pairs of steps: fmpy samples an output after fmi2DoStep and before it
    # applies the next input, so at odd samples its held input is the one the library sees.
    rng = np.random.default_rng(4)
    values = np.repeat(rng.uniform(-1, 1, n // 2 + 1), 2)[:n]
    return [(k * h, float(values[k])) for k in range(n)]


def test_response_to_an_error_signal_equals_the_library(controller_fmu, tmp_path):
    h, n = 0.05, 200
    rows = error_signal(h, n)
    path = tmp_path / "r.csv"
    write_csv(str(path), np.array(rows, dtype=[("time", np.float64), ("r", np.float64)]))
    result = simulate_fmu(
        controller_fmu,
        stop_time=(n - 1) * h,
        output_interval=h,
        start_values={"scheduling": False, "controllerType": 1, **PARAMS},
        input=read_csv(str(path)),
        output=["u", "e"],
    )
    e_csv = tmp_path / "e.csv"
    e_csv.write_text("time,e\n" + "\n".join(f"{t!r},{e!r}" for t, e in rows) + "\n")
    p = ",".join(str(PARAMS[k]) for k in ("fixed_Kp", "fixed_Ki", "fixed_Kd", "fixed_lambda", "fixed_mu"))
    lines = fopid("respond", "--controller", p, "--input", str(e_csv), "--step", str(h)).split()[1:]
    library = np.array([float(line.split(",")[1]) for line in lines])
    assert len(result) == n
    compared = [0] + list(range(1, n, 2))
    assert np.max(np.abs(result["u"][compared] - library[compared])) < 1e-9
    assert np.array_equal(result["e"][compared], np.array([e for _, e in rows])[compared])
