"""`fopid simulate` from outside: the Rust master against a Python master on fmpy's FMU2Slave
(master_loop.py) on the default scenario; against fmpy's simulate_fmu on an FMU written in C
here (tests/external/lag.c); and its answers to bad input."""

import csv
import json
import pathlib
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import master_loop
from conftest import FOPID, ROOT

EXTERNAL = ROOT / "tests" / "external"


def simulate(*args, check=True):
    out = subprocess.run([str(FOPID), "simulate", *map(str, args)], capture_output=True, text=True)
    if check and out.returncode != 0:
        raise AssertionError(f"fopid simulate failed ({out.returncode}):\n{out.stderr}")
    return out


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


# --- the default scenario: Rust master == Python master on fmpy -----------------------------


@pytest.mark.parametrize("controller,code", [("pid", 0), ("fopid", 1)])
def test_default_scenario_matches_fmpy_loop(tmp_path, plant_fmu, controller_fmu, controller, code):
    system = ROOT / "scenarios" / "paper.toml"
    simulate(system, "--compare", "pid,fopid", "--out", tmp_path, "--quiet")
    report = json.loads((tmp_path / "paper-metrics.json").read_text())
    realization = report["realizations"][0]["realization"]
    assert len(realization["plant"]) >= 4, "the scenario switches the plant"
    names, rust = master_loop.assert_matches_rust(
        system, tmp_path / "paper-metrics.json", tmp_path / f"paper-{controller}.csv", code
    )
    # The loop is really switching: several families appear.
    families = set(rust[:, names.index("plant.family")])
    assert len(families) >= 2


# --- an FMU made outside this project ---------------------------------------------------------


def build_lag(dest, model_description=None, platform="linux64", library=True, cflags=()):
    """Compiles tests/external/lag.c and zips it as an FMU; the arguments make broken variants."""
    dest = pathlib.Path(dest)
    build = dest.with_suffix(".build")
    build.mkdir(parents=True, exist_ok=True)
    so = build / "lag.so"
    if not so.exists():
        subprocess.run(
            ["cc", "-shared", "-fPIC", "-O2", "-fvisibility=hidden", *cflags, "-o", str(so), str(EXTERNAL / "lag.c"), "-lm"],
            check=True,
        )
    md = model_description or (EXTERNAL / "modelDescription.xml").read_text()
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", md)
        if library:
            name = "lag.so" if platform == "linux64" else "lag.dll"
            z.write(so, f"binaries/{platform}/{name}")
    return dest


@pytest.fixture(scope="module")
def lag_fmu(tmp_path_factory):
    return build_lag(tmp_path_factory.mktemp("lag") / "Lag.fmu")


def write_input(path, rows):
    with open(path, "w") as f:
        f.write("time,lag.u\n")
        for t, u in rows:
            f.write(f"{t!r},{u!r}\n")


INPUT = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (5.0, 1.0), (7.0, 3.0), (10.0, 3.0)]


def lag_system(tmp, fmu, extra="", step=0.05, stop=10.0):
    text = f"""record = ["lag.u", "lag.y", "lag.y_plus", "lag.n"]
[experiment]
stop = {stop}
step = {step}
[[fmu]]
name = "lag"
path = "{fmu}"
start = {{ T = 0.7, k = 1.5 }}
[input]
csv = "input.csv"
{extra}
"""
    write_input(tmp / "input.csv", INPUT)
    (tmp / "lag.toml").write_text(text)
    return tmp / "lag.toml"


def test_external_fmu_is_valid(lag_fmu):
    assert validate_fmu(str(lag_fmu)) == []


def test_external_fmu_matches_fmpy_and_the_exact_solution(tmp_path, lag_fmu):
    system = lag_system(tmp_path, lag_fmu)
    simulate(system, "--out", tmp_path, "--quiet")
    names, rust = read_csv(tmp_path / "lag.csv")
    assert names == ["time", "lag.u", "lag.y", "lag.y_plus", "lag.n"]
    t = rust[:, 0]
    # fmpy: same input table (its interpolation: linear, a repeated time is a jump).
    signal = np.array(INPUT, dtype=[("time", np.float64), ("u", np.float64)])
    res = simulate_fmu(
        str(lag_fmu),
        start_time=0.0,
        stop_time=10.0,
        step_size=0.05,
        output_interval=0.05,
        input=signal,
        start_values={"T": 0.7, "k": 1.5},
        output=["y", "n"],
    )
    assert len(res) == len(t)
    assert np.abs(res["time"] - t).max() < 1e-12
    # y has no feedthrough, so fmpy's samples (taken after each step) equal the master's.
    assert np.abs(res["y"] - rust[:, 2]).max() < 1e-9
    assert np.array_equal(res["n"], rust[:, 4])
    # The exact response of y' = (k u - y)/T to the piecewise-constant samples of u.
    u = rust[:, 1]
    y = np.zeros_like(t)
    a = np.exp(-0.05 / 0.7)
    for i in range(1, len(t)):
        y[i] = y[i - 1] * a + 1.5 * u[i - 1] * (1 - a)
    assert np.abs(y - rust[:, 2]).max() < 1e-12
    # y_plus = y + d u uses this step's u: the feedthrough has no one-step delay.
    assert np.abs(rust[:, 3] - (rust[:, 2] + 0.5 * u)).max() < 1e-15
    # The input: 0 before 1 s, 1 from 1 s on (a repeated time is a jump), a ramp from 5 to 7 s.
    assert u[t.searchsorted(0.95)] == 0.0 and u[t.searchsorted(1.0)] == 1.0
    assert abs(u[t.searchsorted(6.0)] - 2.0) < 1e-12


def test_external_fmu_three_instances_in_a_chain_match_the_python_master(tmp_path, lag_fmu):
    """Three instances of the C FMU chained through their feedthrough outputs (a.u -> a.y_plus
    -> b.u -> b.y_plus -> c.u): the connections are listed last-first, the master must order
    them so c sees this step's values."""
    write_input(tmp_path / "input.csv", INPUT)
    (tmp_path / "input.csv").write_text((tmp_path / "input.csv").read_text().replace("lag.u", "a.u"))
    text = f"""record = ["a.u", "a.y_plus", "b.u", "b.y_plus", "c.u", "c.y"]
[experiment]
stop = 10.0
step = 0.1
[[fmu]]
name = "a"
path = "{lag_fmu}"
start = {{ T = 0.5, k = -0.8 }}
[[fmu]]
name = "b"
path = "{lag_fmu}"
start = {{ T = 1.3, k = 1.0, d = 2.0 }}
[[fmu]]
name = "c"
path = "{lag_fmu}"
[[connection]]
from = "b.y_plus"
to = "c.u"
[[connection]]
from = "a.y_plus"
to = "b.u"
[input]
csv = "input.csv"
"""
    system = tmp_path / "chain.toml"
    system.write_text(text)
    simulate(system, "--out", tmp_path, "--quiet")
    names, rust = read_csv(tmp_path / "chain.csv")
    # The input has a jump and a ramp: give the Python master
    # the master's own samples of a.u, then everything downstream must agree.
    events = {"a.u": [(k, u) for k, u in enumerate(rust[:, 1])]}
    py_names, py_rows = master_loop.run(system, events=events)
    assert names == py_names
    py = np.array(py_rows)
    assert np.abs(rust - py).max() < 1e-12
    # No extra delay along the chain: c.u at t_k is b's feedthrough of a's of a.u at t_k.
    k = names.index
    assert np.abs(rust[:, k("b.u")] - rust[:, k("a.y_plus")]).max() == 0.0
    assert np.abs(rust[:, k("c.u")] - rust[:, k("b.y_plus")]).max() == 0.0
    assert np.abs(rust[:, k("c.y")]).max() > 0.1


def test_discard_stops_the_run_and_keeps_the_results(tmp_path, lag_fmu):
    system = lag_system(tmp_path, lag_fmu)
    text = system.read_text().replace("start = { T = 0.7, k = 1.5 }", "start = { T = 0.7, k = 1.5, failAt = 2.0 }")
    system.write_text(text)
    out = simulate(system, "--out", tmp_path, check=False)
    assert out.returncode == 1, out.stderr
    assert "lag: fmi2DoStep returned Discard at t = 2 s" in out.stderr
    # The FMU's own log message reaches the terminal with its status and category.
    assert "[lag] Discard logStatusDiscard: refusing the step at t = 2" in out.stderr
    names, rust = read_csv(tmp_path / "lag.csv")
    assert rust[-1, 0] == pytest.approx(2.0, abs=1e-12)
    assert len(rust) == 41


def test_an_fmu_that_ends_the_simulation_ends_the_run_as_in_fmpy(tmp_path):
    """FMI 2.0 lets a slave end the simulation: fmi2Discard, then fmi2Terminated true (the
    Reference FMU Stair does this). The master ends the run there with exit 0, a note and a
    last row at fmi2LastSuccessfulTime, the same rows fmpy.simulate_fmu gives."""
    ends = build_lag(tmp_path / "ends" / "Lag.fmu", cflags=("-DLAG_TERMINATE",))
    system = lag_system(tmp_path, ends)
    system.write_text(system.read_text().replace("start = { T = 0.7, k = 1.5 }", "start = { T = 0.7, k = 1.5, failAt = 2.0 }"))
    out = simulate(system, "--out", tmp_path, check=False)
    assert out.returncode == 0, out.stderr
    assert "note: lag ended the simulation at t = 2 s" in out.stderr, out.stderr
    names, rust = read_csv(tmp_path / "lag.csv")
    signal = np.array(INPUT, dtype=[("time", np.float64), ("u", np.float64)])
    res = simulate_fmu(str(ends), start_time=0.0, stop_time=10.0, step_size=0.05, output_interval=0.05,
                       input=signal, start_values={"T": 0.7, "k": 1.5, "failAt": 2.0}, output=["y", "n"])
    assert len(res) == len(rust), (len(res), len(rust))
    assert np.abs(res["time"] - rust[:, 0]).max() < 1e-12
    assert np.abs(res["y"] - rust[:, 2]).max() < 1e-12 and np.array_equal(res["n"], rust[:, 4])


def test_after_fatal_the_master_calls_the_fmu_no_more(tmp_path):
    """FMI 2.0 (2.1.3): after fmi2Fatal no call of the instance is allowed, not even
    fmi2FreeInstance. This lag variant ends the process with status 99 on any later call."""
    fatal = build_lag(tmp_path / "fatal" / "Lag.fmu", cflags=("-DLAG_FATAL",))
    system = lag_system(tmp_path, fatal)
    text = system.read_text().replace("start = { T = 0.7, k = 1.5 }", "start = { T = 0.7, k = 1.5, failAt = 2.0 }")
    system.write_text(text)
    out = simulate(system, "--out", tmp_path, check=False)
    assert "called after fmi2Fatal" not in out.stderr, out.stderr
    assert out.returncode == 1, (out.returncode, out.stderr)
    assert "lag: fmi2DoStep returned Fatal at t = 2 s" in out.stderr, out.stderr
    names, rust = read_csv(tmp_path / "lag.csv")
    assert len(rust) == 41 and rust[-1, 0] == pytest.approx(2.0, abs=1e-12)


# --- bad input: exit status 2 and a message that says what to fix ------------------------------


def variant(tmp_path, name, **kwargs):
    return build_lag(tmp_path / f"{name}.fmu", **kwargs)


def md_with(old, new):
    return (EXTERNAL / "modelDescription.xml").read_text().replace(old, new)


CASES = {
    "missing": (lambda p: p / "nowhere.fmu", "no such file"),
    "not a zip": (lambda p: (p / "text.fmu").write_text("hello") and p / "text.fmu", "is not a zip archive"),
    "fmi 1.0": (
        lambda p: variant(p, "fmi1", model_description=md_with('fmiVersion="2.0"', 'fmiVersion="1.0"')),
        "is an FMI 1.0 FMU",
    ),
    "fmi 3.0": (
        lambda p: variant(p, "fmi3", model_description=md_with('fmiVersion="2.0"', 'fmiVersion="3.0"')),
        "is an FMI 3.0 FMU",
    ),
    "no linux64": (lambda p: variant(p, "win", platform="win64"), "has no binaries/linux64/lag.so (platforms in the archive: win64)"),
    "missing fmi2DoStep": (
        lambda p: variant(p, "nostep", cflags=["-DLAG_WITHOUT_DO_STEP"]),
        "does not export the mandatory FMI 2.0 functions fmi2DoStep",
    ),
    "model exchange only": (
        lambda p: variant(
            p,
            "me",
            model_description=md_with(
                '<CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true"/>',
                '<ModelExchange modelIdentifier="lag"/>',
            ),
        ),
        "model-exchange-only",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_fmu_files(tmp_path, case):
    make, message = CASES[case]
    fmu = make(tmp_path)
    system = lag_system(tmp_path, fmu)
    out = simulate(system, "--out", tmp_path / "out", check=False)
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert message in out.stderr, out.stderr
    assert "panicked" not in out.stderr


@pytest.mark.parametrize(
    "extra,message",
    [
        ('[[connection]]\nfrom = "lag.y"\nto = "lag.nope"', 'has no variable "nope"'),
        ('[[connection]]\nfrom = "lag.n"\nto = "lag.u"', "type mismatch, lag.n is Integer but lag.u is Real"),
        ('[[connection]]\nfrom = "lag.y_plus"\nto = "lag.u"', "algebraic loop"),
        ('[[connection]]\nfrom = "lag.u"\nto = "lag.u"', "lag.u is not an output"),
        ('[[connection]]\nfrom = "other.y"\nto = "lag.u"', 'no instance "other"'),
        ('[[connection]]\nfrom = "lag.y"\nto = "lag.u"', "lag.u is set both by a connection and by the input file"),
        ('[[connection]]\nfrom = "lag.y"\nto = "lag.u"\n[[connection]]\nfrom = "lag.y"\nto = "lag.u"', "lag.u is the target of more than one connection"),
    ],
)
def test_bad_connections(tmp_path, lag_fmu, extra, message):
    out = simulate(lag_system(tmp_path, lag_fmu, extra=extra), "--out", tmp_path / "out", check=False)
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert message in out.stderr, out.stderr


@pytest.mark.parametrize("step", ["0.0", "-0.1"])
def test_bad_step(tmp_path, lag_fmu, step):
    out = simulate(lag_system(tmp_path, lag_fmu, step=step), "--out", tmp_path / "out", check=False)
    assert out.returncode == 2
    assert "the communication step must be > 0" in out.stderr, out.stderr


@pytest.mark.parametrize(
    "old,new,message",
    [
        ("T = 0.7", 'T = "slow"', "start value for lag.T: type mismatch"),
        ("step = 0.05", "step = 0.05\noutput_interval = 0.07", "must be a whole multiple of step"),
    ],
)
def test_bad_system_values(tmp_path, lag_fmu, old, new, message):
    system = lag_system(tmp_path, lag_fmu)
    system.write_text(system.read_text().replace(old, new))
    out = simulate(system, "--out", tmp_path / "out", check=False)
    assert out.returncode == 2
    assert message in out.stderr, out.stderr


def fmpy_lag(fmu, stop, output_interval=0.05):
    signal = np.array(INPUT, dtype=[("time", np.float64), ("u", np.float64)])
    return simulate_fmu(str(fmu), start_time=0.0, stop_time=stop, step_size=0.05, output_interval=output_interval,
                        input=signal, start_values={"T": 0.7, "k": 1.5}, output=["y", "n"])


def test_a_stop_time_off_the_step_grid_shortens_the_last_step_as_fmpy_does(tmp_path, lag_fmu):
    system = lag_system(tmp_path, lag_fmu, stop=10.01)
    simulate(system, "--out", tmp_path, "-q")
    names, rust = read_csv(tmp_path / "lag.csv")
    res = fmpy_lag(lag_fmu, 10.01)
    assert rust[-1, 0] == 10.01 and abs(rust[-1, 0] - rust[-2, 0] - 0.01) < 1e-12
    assert len(res) == len(rust) and np.abs(res["time"] - rust[:, 0]).max() < 1e-12
    assert np.abs(res["y"] - rust[:, 2]).max() < 1e-12 and np.array_equal(res["n"], rust[:, 4])


def test_an_output_interval_thins_the_rows_as_fmpy_does(tmp_path, lag_fmu):
    """output_interval = 0.25 with step = 0.05: fmpy's row times, and the rows of the full
    run at those times (the master still steps at 0.05; only the recording is thinned)."""
    full = lag_system(tmp_path, lag_fmu)
    simulate(full, "--out", tmp_path / "full", "-q")
    _, every = read_csv(tmp_path / "full" / "lag.csv")
    system = lag_system(tmp_path, lag_fmu)
    system.write_text(system.read_text().replace("step = 0.05", "step = 0.05\noutput_interval = 0.25"))
    simulate(system, "--out", tmp_path, "-q")
    _, rust = read_csv(tmp_path / "lag.csv")
    res = fmpy_lag(lag_fmu, 10.0, output_interval=0.25)
    assert len(rust) == 41 == len(res)
    assert np.abs(res["time"] - rust[:, 0]).max() < 1e-12
    assert np.array_equal(rust, every[::5])


def test_integers_are_written_as_fmpy_writes_them(tmp_path, lag_fmu):
    """An Integer column is whole numbers in the CSV (n = 3, not 3.0), as in fmpy's files."""
    system = lag_system(tmp_path, lag_fmu)
    simulate(system, "--out", tmp_path, "-q")
    lines = (tmp_path / "lag.csv").read_text().splitlines()
    header = lines[0].replace('"', "").split(",")
    n = header.index("lag.n")
    values = [line.split(",")[n] for line in lines[1:]]
    assert values[:3] == ["0", "1", "2"], values[:3]
    assert all(v.lstrip("-").isdigit() for v in values)
    y = header.index("lag.y")
    assert "." in lines[5].split(",")[y] or "e" in lines[5].split(",")[y]


def test_an_empty_record_list_records_nothing(tmp_path, lag_fmu):
    system = lag_system(tmp_path, lag_fmu)
    system.write_text(system.read_text().replace('record = ["lag.u", "lag.y", "lag.y_plus", "lag.n"]', "record = []"))
    out = simulate(system, "--out", tmp_path / "out", "-q")
    assert out.returncode == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["lag-metrics.json"]


def test_help_explains_every_option():
    out = subprocess.run([str(FOPID), "simulate", "--help"], capture_output=True, text=True, check=True).stdout
    for option in ["--compare", "--runs", "--seed", "--out", "--json", "--quiet", "Exit status"]:
        assert option in out


def test_once_per_process_fmu_gets_one_instance(tmp_path):
    fmu = variant(
        tmp_path,
        "once",
        model_description=md_with(
            'canHandleVariableCommunicationStepSize="true"',
            'canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="true"',
        ),
    )
    text = f"""[experiment]
stop = 1.0
step = 0.1
[[fmu]]
name = "a"
path = "{fmu}"
[[fmu]]
name = "b"
path = "{fmu}"
"""
    (tmp_path / "two.toml").write_text(text)
    out = simulate(tmp_path / "two.toml", "--out", tmp_path / "out", check=False)
    assert out.returncode == 2
    assert "canBeInstantiatedOnlyOncePerProcess" in out.stderr, out.stderr
    # One instance is fine.
    (tmp_path / "one.toml").write_text(text.split('[[fmu]]\nname = "b"')[0])
    simulate(tmp_path / "one.toml", "--out", tmp_path / "out", "--quiet")
