"""`fopid design` from outside: the shipped example's FMUs pass fmpy's validation, its scenario
runs in the Rust master and in a Python master on fmpy with the same trajectories, the output
is deterministic, and every kind of bad process file is refused with its message, exit status
2 and nothing written."""

import json
import shutil
import subprocess

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

import master_loop
from conftest import FOPID, ROOT

EXAMPLE = ROOT / "examples" / "water-heater.toml"
# The water heater (reverse-acting controller, K > 0) and the cooler (direct acting, K < 0:
# the controller FMU runs with action = -1).
EXAMPLES = ["water-heater", "cooler"]


def run(*args):
    return subprocess.run([str(FOPID), *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module", params=EXAMPLES)
def design(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / request.param
    p = run("design", ROOT / "examples" / f"{request.param}.toml", "--out", out, "-q")
    assert p.returncode == 0, p.stderr
    return out


@pytest.mark.parametrize("name", ["FopidController", "TestBenchPlant"])
def test_designed_fmus_pass_fmpy_validation(design, name):
    problems = validate_fmu(str(design / f"{name}.fmu"))
    assert problems == [], problems


@pytest.mark.parametrize("controller,code", [("pid", 0), ("fopid", 1)])
def test_designed_scenario_matches_the_fmpy_loop(design, controller, code):
    names, rust = master_loop.assert_matches_rust(
        design / "scenario.toml",
        design / "scenario" / "scenario-metrics.json",
        design / "scenario" / f"scenario-{controller}.csv",
        code,
    )
    # The plant plays the user's points (family 5), several of them.
    assert set(rust[:, names.index("plant.family")]) == {5.0}
    assert len(set(rust[:, names.index("plant.plantParameter")])) >= 3
    # The controller was scheduled by the design's map, inside its domain, with no fallback.
    assert rust[:, names.index("controller.inDomain")].min() == 1.0
    assert rust[:, names.index("controller.fallback")].max() == 0.0


def test_the_report_shows_the_check_points_and_the_margins(design):
    report = json.loads((design / "report.json").read_text())
    assert report["fopid_quality"]["meets_targets"] is True
    assert report["pid_quality"]["meets_targets"] is True
    # The cooler's gains are negative: its controllers too, and the FMU acts directly.
    sign = -1 if design.name == "cooler" else 1
    assert report["design"]["action"] == sign
    for p in report["design"]["points"]:
        assert p["reduced"]["K"] * sign > 0
        for c in ("pid", "fopid"):
            assert p["tuned"][c]["Kp"] * sign > 0 and p["tuned"][c]["Ki"] * sign > 0
    assert report["fopid_quality"]["unstable"] == 0 and report["pid_quality"]["unstable"] == 0
    for p in report["design"]["points"]:
        for c in ("pid", "fopid"):
            check = p[c]["check"]
            assert check["stable"] and check["Ms"] > 1.0 and check["gain_margin"] > 1.0
    md = (design / "report.md").read_text()
    assert "## Off the design points: the check points" in md and "GM | PM | Ms" in md
    assert report["scenario"]["diverged"] == 0
    # The verdict: nothing wrong, and the map reproduces its own points.
    assert report["problems"] == [] and "**Verdict: no problem found.**" in md
    for c in ("pid", "fopid"):
        own = report[f"{c}_own_points"]
        assert own["reproduces"] and own["fallbacks"] == 0 and own["max_ratio"] <= 1.02, own
    # Check points are judged against the optimum on the full process, which no scheduled
    # or SOPTD-optimal controller beats.
    for check in report["design"]["checks"]:
        for c in ("pid", "fopid"):
            k = check[c]
            assert k["J_opt_full"] <= min(k["J_full"], k["J_ga_full"]) and k["ratio"] >= 1.0, k
            assert k["tracks"] and k["final_error"] <= 0.01, k


def test_a_time_limit_refuses_a_design_before_it_starts(tmp_path):
    out = tmp_path / "out"
    p = run("design", EXAMPLE, "--out", out, "-q", "--time-limit", "0.5")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "(estimated), more than --time-limit 0.5 s" in p.stderr, p.stderr
    assert not out.exists(), "nothing is written"


def test_same_seed_same_bytes(design):
    """The shipped example folder was written by another run (tools/bless.sh): the same file
    and seed give the same bytes, and the golden files are current."""
    shipped = ROOT / "examples" / design.name
    for name in ["reduced.json", "tuned.json", "rbf.json", "schedule.json", "schedule-report.json",
                 "processes.json", "scheduling.json", "start-values.json", "scenario.toml", "figures/schedule.svg", "figures/steps.svg",
                 "scenario/scenario.svg"]:
        assert (design / name).read_bytes() == (shipped / name).read_bytes(), (
            f"examples/{design.name}/{name} differs from what `fopid design` writes now: run `bash tools/bless.sh`"
        )


def test_a_designs_figures_carry_its_names_and_units(design):
    """A user's design is titled for its process, not for the paper's Figs. 11-12, and its
    axes carry the process file's units (`[output]`, `[actuator]`, `[scheduling]`); the
    scenario's CSV units are in the metrics JSON beside it. (The figures were rendered to
    PNG and looked at; this checks the texts they carry.)"""
    units = {"water-heater": ("degC", "kW"), "cooler": ("degC", "%")}
    y, u = units[design.name]
    scenario = (design / "scenario" / "scenario.svg").read_text()
    assert f"{design.name}: RBF-scheduled PID" in scenario and "Fig. 1" not in scenario
    assert f"output y ({y})" in scenario and f"control signal u ({u})" in scenario
    assert "(-)" not in scenario.split("orders")[0], "no unitless axis before the orders panel"
    schedule = (design / "figures" / "schedule.svg").read_text()
    assert f"Kp ({u}/{y})" in schedule and "flow (L/s)" in schedule
    steps = (design / "figures" / "steps.svg").read_text()
    assert f"outlet temperature ({y}/{u})" in steps and "full - SOPTD" in steps
    metrics = json.loads((design / "scenario" / "scenario-metrics.json").read_text())
    assert metrics["units"]["plant.y"] == y and metrics["units"]["controller.u"] == u


def test_the_designed_controller_has_the_actuators_limits(design):
    """[actuator] min and max become the designed controller FMU's own defaults (and a
    direct-acting design's action = -1): in its model description and as fmpy reads them
    from an instance (the GUID, a hash of that description, accepted)."""
    limits = {"water-heater": (0.0, 36.0, 1), "cooler": (0.0, 100.0, -1)}
    lo, hi, action = limits[design.name]
    fmu = str(design / "FopidController.fmu")
    md = read_model_description(fmu)
    start = {v.name: v.start for v in md.modelVariables}
    assert (start["limitOutput"], float(start["uMin"]), float(start["uMax"])) == ("true", lo, hi), start
    assert int(start["action"]) == action
    assert validate_fmu(fmu) == []
    unzipdir = extract(fmu)
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="FopidController",
                          instanceName="limits")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        assert slave.getReal([vr["uMin"], vr["uMax"]]) == [lo, hi]
        assert slave.getBoolean([vr["limitOutput"]]) == [True]
        assert slave.getInteger([vr["action"]]) == [action]
        slave.exitInitializationMode()
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    # The design's scenario plays the linearized points in deviation variables, where the
    # absolute limits do not apply: it says so and turns them off.
    scenario = (design / "scenario.toml").read_text()
    assert "limitOutput = false" in scenario and "deviation variables" in scenario


GOOD = "gain = 3\nlags = [3, 1]\ndelay = 0.5\n"


def six(last):
    text = 'name = "t"\n'
    for i in range(1, 6):
        text += f"[[point]]\ngain = 3\nlags = [{2 + i}, 1]\ndelay = 0.5\n"
    return text + "[[point]]\n" + last


BAD = [
    (six("num = [1, 0, 0]\nden = [1, 1]\n"), "improper"),
    (six("num = [1]\nden = [1, -0.5]\n"), "pole at s = 0.5 is unstable"),
    (six("num = [1]\nden = [1, 2, 0]\n"), "pole at s = 0: the process is integrating"),
    (six("gain = 1\nlags = [2]\ndelay = -1\n"), "delay = -1: a delay cannot be negative"),
    (six("gain = 0\nlags = [2]\n"), "the DC gain is 0"),
    (six("gain = nan\nlags = [2]\n"), "gain = NaN: every number must be finite"),
    (six(GOOD), "the same process as 'point 1'"),
    ('name = "t"\n[[point]]\n' + GOOD, "a design needs at least 6"),
    (six(GOOD.replace("gain", "gian")), "unknown field `gian`"),
    (six(GOOD) + "colour = 1\n", "unknown field `colour`"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m for _, m in BAD])
def test_bad_process_files_say_what_to_fix_and_write_nothing(tmp_path, text, message):
    path = tmp_path / "process.toml"
    path.write_text(text)
    out = tmp_path / "out"
    p = run("design", path, "--out", out, "-q")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert message in p.stderr, p.stderr
    assert str(path) in p.stderr, "the message names the file"
    assert not out.exists(), "nothing is written when the file has an error"
