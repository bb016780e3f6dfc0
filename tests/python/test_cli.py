"""The command line as a new user meets it: a closed pipe ends quietly, a diverged loop is
never silent, misspelled names get a suggestion, a Boolean must be a Boolean, and `fopid`
works from any directory."""

import json
import subprocess

import pytest

from conftest import FOPID, ROOT, fmu_path


def run(*args, cwd=None):
    return subprocess.run([str(FOPID), *map(str, args)], capture_output=True, text=True, cwd=cwd)


E_CSV = "time,e\n0,1\n0.05,0.5\n0.1,0.25\n"


@pytest.mark.parametrize(
    "args,repeat",
    [
        (["table"], 5),
        (["evaluate", "--plant", "P4:1.05"], 5),
        (["evaluate", "--plant", "P4:1.05", "--json"], 5),
        (["tune", "--plant", "P2:0.5", "--generations", "3", "--json"], 2),
        (["respond", "--controller", "0.8,0.4,0.3,0.97,0.6", "--input", "{tmp}/e.csv"], 5),
        (["simulate", ROOT / "scenarios/paper.toml", "--compare", "pid,fopid", "--json", "-q", "--out", "{tmp}"], 2),
        (["figures", "-q", "--out", "{tmp}"], 1),
        (["offgrid", "-q", "--per-family", "1", "--out", "{tmp}/o.json", "--figure", "{tmp}/o.svg"], 1),
        (["package", "--help"], 5),
        (["--help"], 5),
    ],
)
def test_a_closed_pipe_exits_quietly(tmp_path, args, repeat):
    if args[0] == "simulate":
        fmu_path("FopidController")
    (tmp_path / "e.csv").write_text(E_CSV)
    args = [str(a).replace("{tmp}", str(tmp_path)) for a in args]
    for _ in range(repeat):
        p = subprocess.Popen([str(FOPID), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        p.stdout.close()  # the reader is gone before the first line
        err = p.stderr.read().decode()
        assert p.wait() == 0, err
        assert "panicked" not in err and "Broken pipe" not in err, err


def test_a_diverged_evaluation_is_flagged_in_text_json_and_status():
    # The paper's network without the supervisor on P1(12): mu = 2, the loop blows up.
    args = ["evaluate", "--plant", "P1:12", "--network", "paper", "--no-supervisor"]
    out = run(*args)
    assert out.returncode == 3, out
    assert "DIVERGED" in out.stdout and "diverged" in out.stderr
    out = run(*args, "--json")
    assert out.returncode == 3
    report = json.loads(out.stdout)
    assert report["diverged"] is True and report["diverged_full"] is True
    # The default map with its supervisor on the same plant: stable, status 0.
    out = run("evaluate", "--plant", "P1:12", "--json")
    assert out.returncode == 0 and json.loads(out.stdout)["diverged"] is False


def diverging_system(tmp_path):
    (tmp_path / "loop.toml").write_text(
        f"""record = ["plant.y", "controller.u"]
[experiment]
stop = 60.0
step = 0.05
[[fmu]]
name = "plant"
path = "{fmu_path('TestBenchPlant')}"
start = {{ family = 0, soptd_K = 1.0, soptd_L = 2.0, soptd_tau1 = 1.0, soptd_tau2 = 0.0 }}
[[fmu]]
name = "controller"
path = "{fmu_path('FopidController')}"
start = {{ r = 1.0, scheduling = false, controllerType = 0, fixed_Kp = 3.0, fixed_Ki = 2.0, fixed_Kd = 0.0 }}
[[connection]]
from = "controller.u"
to = "plant.u"
[[connection]]
from = "plant.y"
to = "controller.y"
[metrics]
setpoint = "controller.r"
output = "plant.y"
control = "controller.u"
"""
    )
    return tmp_path / "loop.toml"


def test_a_diverged_simulation_is_flagged_in_text_json_and_status(tmp_path):
    system = diverging_system(tmp_path)
    out = run("simulate", system, "--out", tmp_path / "out", "-q")
    assert out.returncode == 3, out
    assert "DIVERGED: 1 of 1 runs" in out.stdout and "diverged" in out.stderr
    out = run("simulate", system, "--out", tmp_path / "out", "-q", "--json")
    assert out.returncode == 3
    report = json.loads(out.stdout)
    assert report["realizations"][0]["runs"][0]["metrics"]["whole"]["diverged"] is True


@pytest.mark.parametrize(
    "wrong,right",
    [
        ("controller.tua2", "tau2"),  # a transposition
        ("plant.familx", "family"),  # one wrong letter
        ("controller.lamda", "lambda"),  # one letter missing
        ("controller.TAU2", "tau2"),  # the wrong case
        ("plant.Y", "y"),
        ("controler.u", "controller"),  # an instance
    ],
)
def test_misspelled_names_get_a_suggestion(tmp_path, wrong, right):
    system = diverging_system(tmp_path)
    system.write_text(system.read_text().replace('record = ["plant.y", "controller.u"]', f'record = ["{wrong}"]'))
    out = run("simulate", system, "--out", tmp_path / "out")
    assert out.returncode == 2
    assert f'did you mean "{right}"?' in out.stderr, out.stderr


def test_a_boolean_given_as_an_integer_is_refused(tmp_path):
    system = diverging_system(tmp_path)
    system.write_text(system.read_text().replace("scheduling = false", "scheduling = 0"))
    out = run("simulate", system, "--out", tmp_path / "out")
    assert out.returncode == 2
    assert "is Boolean but the value is the integer 0: write true or false" in out.stderr, out.stderr


def test_quiet_still_shows_the_fmus_errors(tmp_path):
    system = diverging_system(tmp_path)
    # Output limits the controller refuses at initialization (bad input: status 2): its
    # error message must show, -q or not.
    system.write_text(system.read_text().replace("r = 1.0,", "r = 1.0, uMin = 5.0, uMax = 1.0, limitOutput = true,"))
    out = run("simulate", system, "--out", tmp_path / "out", "-q")
    assert out.returncode == 2, out
    assert "[controller] Error logStatusError: fmi2GetReal: uMin (5) must be below uMax (1)" in out.stderr, out.stderr
    assert "panicked" not in out.stderr


def test_fopid_works_from_another_directory(tmp_path):
    out = run("evaluate", "--plant", "P2:0.35", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["decision"]["source"] == "network"
    out = run("evaluate", "--plant", "P2:0.35", "--schedule", tmp_path / "missing.json", cwd=tmp_path)
    assert out.returncode == 2 and "cannot read" in out.stderr


def test_an_unknown_family_says_what_to_write():
    out = run("evaluate", "--plant", "P9:1")
    assert out.returncode == 2
    assert "use P1, P2, P3 or P4" in out.stderr and "0 = SOPTD" not in out.stderr


def test_one_exit_status_convention():
    """0 success, 1 a run an FMU stopped, 2 bad input, 3 a result that must not pass: stated
    in the top-level help, and the same for each subcommand (1 is test_master.py's Discard
    and Fatal runs; 3 is tested for evaluate and simulate above and for design in
    tests/design.rs, whose problems list decides it)."""
    help_text = run("--help").stdout
    assert "Exit status (every subcommand): 0 success; 1 a run an FMU stopped" in help_text
    assert run("evaluate", "--plant", "P1:12").returncode == 0
    for bad in (
        ["evaluate", "--soptd", "1,2,3"],
        ["evaluate", "--plant", "P9:1"],
        ["tune", "--plant", "P1:0"],
        ["simulate", "no-such-file.toml"],
        ["design", "no-such-file.toml", "--out", "x"],
        ["no-such-command"],
    ):
        assert run(*bad).returncode == 2, bad


ODD = [
    (["offgrid", "--per-family", "0"], "0 is not in 1.."),
    (["tune", "--soptd=-2,0.8,3,0.5"], "K must be > 0"),
    (["tune", "--soptd", "-2,0.8,3,0.5"], "K must be > 0"),  # a negative number needs no '='
    (["tune", "--soptd", "0,0.8,3,0.5"], "K must be > 0"),
    (["tune", "--soptd", "1,-1,3,0.5"], "must be >= 0"),
    (["tune", "--soptd", "1,1,1,0", "--generations", "0"], "0 is not in 1.."),
    (["tune", "--soptd", "1,1,1,0", "--step", "10"], "samples over the 20 s horizon"),
    (["tune", "--json"], "--json prints the result of one plant"),
    (["evaluate", "--soptd", "-2,0.8,3,0.5", "--controller", "-1,-0.5,0"], None),  # parsed, then judged
    (["simulate", "{system}", "--seed", "3", "-q"], "nothing in the run is random"),
    (["simulate", ROOT / "scenarios/paper.toml", "--compare", "pid,pid", "-q"], "names pid twice"),
]


@pytest.mark.parametrize("args,message", ODD, ids=[" ".join(map(str, a))[:60] for a, _ in ODD])
def test_odd_input_is_refused_with_what_to_fix(tmp_path, args, message):
    """Each odd input of the CLI issue: exit 2 and a message that says what to fix, before
    any work (the tune cases would otherwise run the GA or rewrite data/tuned.json)."""
    system = diverging_system(tmp_path)
    args = [str(a).replace("{system}", str(system)) for a in args]
    out = run(*args, "--out", tmp_path / "o") if args[0] == "simulate" else run(*args)
    if message is None:
        assert "unexpected argument" not in out.stderr, out.stderr
        assert out.returncode in (0, 3), out
        return
    assert out.returncode == 2, out
    assert message in out.stderr, out.stderr
    assert "panicked" not in out.stderr


def test_simulate_does_not_write_into_the_shipped_results_by_default(tmp_path):
    """Without --out, `simulate` writes into ./out, never over the shipped results/."""
    system = diverging_system(tmp_path)
    shipped = {p: p.read_bytes() for p in (ROOT / "results").glob("*.*")}
    out = run("simulate", system, "-q", cwd=tmp_path)
    assert out.returncode in (0, 3), out
    assert (tmp_path / "out" / "loop-metrics.json").is_file(), sorted(tmp_path.rglob("*"))
    assert {p: p.read_bytes() for p in (ROOT / "results").glob("*.*")} == shipped


def respond(tmp_path, text, *extra):
    path = tmp_path / "e.csv"
    path.write_text(text)
    return run("respond", "--controller", "0.8,0.4,0.3,0.97,0.6", "--input", path, *extra)


def parse_u(out):
    rows = [line.split(",") for line in out.stdout.split()[1:]]
    return [float(t) for t, _ in rows], [float(u) for _, u in rows]


def test_respond_holds_e_from_each_time_to_the_next(tmp_path):
    """e given only where it changes (sparse) and at every sample (dense) give the same u at
    every sample instant: e = 1 at t = 0 and t = 2 is 41 samples, not two."""
    sparse = respond(tmp_path, "time,e\n0,1\n2,1\n")
    assert sparse.returncode == 0, sparse.stderr
    dense = respond(tmp_path, "time,e\n" + "".join(f"{k * 0.05!r},1\n" for k in range(41)))
    t, u = parse_u(sparse)
    assert len(t) == 41 and t[-1] == pytest.approx(2.0)
    assert (t, u) == parse_u(dense)
    changed = respond(tmp_path, "time,e\n0,1\n1,-0.5\n2,0\n")
    _, v = parse_u(changed)
    assert v[:20] == u[:20] and v[20] != u[20], "the change at t = 1 acts from sample 20 on"


def test_respond_gives_back_evaluates_control_signal(tmp_path):
    """`evaluate --trajectory` writes the closed loop's e and u; `respond` on that e alone
    reproduces u at every sample."""
    traj = tmp_path / "loop.csv"
    ev = run("evaluate", "--plant", "P2:0.35", "--controller", "0.8,0.4,0.3,0.97,0.6", "--trajectory", traj)
    assert ev.returncode == 0, ev.stderr
    rows = [line.split(",") for line in traj.read_text().split()[1:]]
    e_csv = "time,e\n" + "".join(f"{r[0]},{r[4]}\n" for r in rows)
    t, u = parse_u(respond(tmp_path, e_csv))
    assert len(u) == len(rows) > 100
    assert max(abs(a - float(r[3])) for a, r in zip(u, rows)) < 1e-12


@pytest.mark.parametrize(
    "text,message",
    [
        ("t,err\n0,1\n", "the header must be `time,e`"),
        ("time,e\n0,1,3\n", "expected two columns"),
        ("time,e\n0,1\n0.1,1\n0.05,1\n", "times must increase"),
        ("time,e\n0,1\n0.07,1\n", "is not a sample instant"),
        ("time,e\n0,nan\n", "e must be a finite number"),
        ("time,e\n", "no rows"),
    ],
)
def test_respond_refuses_what_it_cannot_mean(tmp_path, text, message):
    out = respond(tmp_path, text)
    assert out.returncode == 2, out
    assert message in out.stderr, out.stderr


def test_a_missing_project_fmu_comes_with_how_to_build_it(tmp_path):
    scenario = tmp_path / "scenario.toml"
    scenario.write_text((ROOT / "examples" / "water-heater" / "scenario.toml").read_text())
    out = run("simulate", scenario, "--out", tmp_path / "o", "-q")
    assert out.returncode == 2, out
    assert "no such file" in out.stderr and "hint: build the project's FMUs there with `fopid package" in out.stderr


def test_progress_reaches_a_log_when_stderr_is_not_a_terminal(tmp_path):
    """Under `2> log` or in CI (no terminal) a long command still says where it is: the
    bar's line as plain text, at once and then every 10 s."""
    out = run("reduce", "--out", tmp_path / "r.json")
    assert out.returncode == 0, out.stderr
    lines = [line for line in out.stderr.splitlines() if "reduce" in line and "/38" in line]
    assert lines, out.stderr
    assert "\x1b[" not in out.stderr, "plain text, no terminal escapes"


def test_a_pipeline_step_that_changes_nothing_leaves_the_file_alone(tmp_path):
    """`fopid reduce` writing the bytes a file already has does not touch it (the shipped data
    is built into the binary: a rewrite would make the next `cargo run` rebuild)."""
    path = tmp_path / "r.json"
    assert run("reduce", "--out", path, "-q").returncode == 0
    before = path.stat().st_mtime_ns
    assert run("reduce", "--out", path, "-q").returncode == 0
    assert path.stat().st_mtime_ns == before


@pytest.mark.parametrize(
    "args",
    [
        ["reduce", "--out", "{ro}/r.json"],
        ["figures", "--out", "{ro}/f"],
        ["offgrid", "--per-family", "1", "--out", "{ro}/o.json", "--figure", "{tmp}/o.svg"],
        ["simulate", ROOT / "scenarios/paper.toml", "--out", "{ro}/s"],
        ["design", ROOT / "examples/water-heater.toml", "--out", "{ro}/d", "--no-package"],
    ],
    ids=["reduce", "figures", "offgrid", "simulate", "design"],
)
def test_an_unwritable_output_is_refused_before_the_work(tmp_path, args):
    """A read-only --out fails at once with the folder named, not after a minute of work (the
    message is the up-front check's: `out::writable_dir`)."""
    import os

    if os.geteuid() == 0:
        # root writes anywhere; a regular file in the path makes it unwritable for root too.
        ro = tmp_path / "a-file"
        ro.write_text("")
    else:
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
    args = [str(a).replace("{ro}", str(ro)).replace("{tmp}", str(tmp_path)) for a in args]
    out = run(*args, "-q")
    assert out.returncode == 2, out
    assert "cannot write into" in out.stderr and "choose another" in out.stderr, out.stderr


def test_tune_and_evaluate_json_share_one_shape():
    """The same things under the same names: the model under "soptd", a controller's
    parameters under "params", "diverged" and "diverged_full" as Booleans."""
    tuned = json.loads(run("tune", "--plant", "P2:0.35", "--generations", "2", "--json").stdout)
    evaluated = json.loads(run("evaluate", "--plant", "P2:0.35", "--json").stdout)
    for key in ["plant", "family", "parameter", "soptd", "j_nyquist", "h", "horizon"]:
        assert key in tuned and key in evaluated, key
    assert tuned["soptd"].keys() == evaluated["soptd"].keys() == {"K", "L", "tau1", "tau2"}
    for name in ["pid", "fopid"]:
        c = tuned[name]
        assert c["params"].keys() == evaluated["params"].keys()
        for key in ["J", "itae", "isco", "isco_transient", "J_full"]:
            assert isinstance(c[key], float) and key in evaluated, key
        assert c["diverged"] is False and c["diverged_full"] is False


def units_system(tmp_path, units):
    (tmp_path / "units.toml").write_text(
        f"""record = ["plant.y", "plant.L", "controller.u", "plant.family"]
[experiment]
stop = 1.0
step = 0.05
[[fmu]]
name = "plant"
path = "{fmu_path('TestBenchPlant')}"
[[fmu]]
name = "controller"
path = "{fmu_path('FopidController')}"
[[connection]]
from = "controller.u"
to = "plant.u"
[[connection]]
from = "plant.y"
to = "controller.y"
{units}
"""
    )
    return tmp_path / "units.toml"


def test_units_come_from_the_descriptions_and_the_units_table(tmp_path):
    """The CSV keeps fmpy's plain column names; the units of its columns are in the metrics
    JSON beside it: the model descriptions' (plant.L is in s), and `[units]` for what they
    do not give. A `[units]` name that is no variable is refused."""
    system = units_system(tmp_path, '[units]\n"plant.y" = "degC"\n"controller.u" = "kW"')
    out = run("simulate", system, "--out", tmp_path / "out", "-q")
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "out" / "units-metrics.json").read_text())
    assert report["units"] == {"time": "s", "plant.L": "s", "plant.y": "degC", "controller.u": "kW"}
    header = (tmp_path / "out" / "units.csv").read_text().splitlines()[0]
    assert header == '"time","plant.y","plant.L","controller.u","plant.family"'
    system = units_system(tmp_path, '[units]\n"plant.nothing" = "degC"')
    out = run("simulate", system, "--out", tmp_path / "out", "-q")
    assert out.returncode == 2 and "plant.nothing" in out.stderr, out.stderr


def test_an_installed_fopid_needs_no_source_tree_and_no_cargo(tmp_path):
    """The binary alone, copied elsewhere as `cargo install` copies it, run from an empty
    directory with no cargo on PATH: every subcommand works, and `package` writes the same
    FMUs as the project's dist/ (the libraries and model descriptions are built into it)."""
    import os
    import shutil

    binary = tmp_path / "bin" / "fopid"
    binary.parent.mkdir()
    shutil.copy2(FOPID, binary)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    assert shutil.which("cargo", path=env["PATH"]) is None, "cargo must not be reachable"
    work = tmp_path / "work"
    work.mkdir()
    (work / "e.csv").write_text(E_CSV)
    shutil.copy(ROOT / "examples" / "water-heater.toml", work / "water-heater.toml")

    def fopid(*args):
        p = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True, cwd=work, env=env)
        assert p.returncode == 0, (args, p.stderr)
        return p

    fopid("package", "--out", "dist")
    for f in ["FopidController.fmu", "TestBenchPlant.fmu"]:
        assert (work / "dist" / f).read_bytes() == open(fmu_path(f[:-4]), "rb").read(), f
    fopid("table")
    fopid("evaluate", "--plant", "P2:0.35")
    fopid("tune", "--plant", "P2:0.35", "--generations", "2")
    fopid("reduce", "--out", "r.json", "-q")
    fopid("train", "--out", "schedule.json", "-q")
    fopid("train", "--network", "paper", "--out", "rbf.json", "-q")
    fopid("figures", "--out", "figures", "-q")
    fopid("respond", "--controller", "0.8,0.4,0.3,0.97,0.6", "--input", "e.csv")
    fopid("offgrid", "--per-family", "1", "--out", "o.json", "--figure", "o.svg", "-q")
    fopid("design", "water-heater.toml", "--out", "wh", "-q")
    assert (work / "wh" / "FopidController.fmu").is_file()
    fopid("simulate", "wh/scenario.toml", "--compare", "pid,fopid", "--out", "sim", "-q")
    assert not any(p.name == "data" for p in work.iterdir()), "nothing read or written under ./data"
    assert os.listdir(tmp_path / "bin") == ["fopid"]


ODD_NUMBERS = ["0", "-1", "-0", "nan", "NaN", "inf", "-inf", "1e308", "1e-300", "4.9e-324",
               "18446744073709551616", "1e", "x", "", "0x10", " 1"]


@pytest.mark.parametrize(
    "args,option",
    [
        (["tune", "--plant", "P2:0.35", "--generations", "1"], "--step"),
        (["tune", "--plant", "P2:0.35", "--step", "0.05"], "--generations"),
        (["tune", "--plant", "P2:0.35", "--generations", "1"], "--seed"),
        (["tune", "--generations", "1"], "--plant=P2:"),
        (["tune", "--generations", "1"], "--plant=P1:"),
        (["tune", "--generations", "1"], "--soptd=1,1,1,"),
        (["tune", "--generations", "1"], "--soptd=1,"),
        (["evaluate"], "--plant=P3:"),
        (["evaluate"], "--plant=P4:"),
        (["evaluate"], "--soptd=2,0.8,"),
        (["evaluate"], "--soptd="),
        (["evaluate", "--plant", "P2:0.35"], "--controller=0.8,0.4,0.3,0.97,"),
        (["evaluate", "--plant", "P2:0.35"], "--controller=0.8,"),
        (["respond", "--controller", "0.8,0.4,0.3,0.97,0.6", "--input", "{tmp}/e.csv"], "--step"),
        (["respond", "--input", "{tmp}/e.csv"], "--controller=1,1,1,1,"),
        (["respond", "--input", "{tmp}/e.csv"], "--controller=1,"),
        (["simulate", "{tmp}/units.toml", "--out", "{tmp}/s"], "--runs"),
        (["simulate", "{tmp}/units.toml", "--out", "{tmp}/s", "--runs", "2"], "--seed"),
        (["offgrid", "--out", "{tmp}/o.json", "--figure", "{tmp}/o.svg", "--seed", "1"], "--per-family"),
        (["reduce", "--out", "{tmp}/r.json"], "--seed"),
        (["design", ROOT / "examples/water-heater.toml", "--out", "{tmp}/d", "--no-package"], "--time-limit"),
    ],
)
def test_no_number_makes_a_subcommand_panic_or_run_away(tmp_path, args, option):
    """Fuzz-style: every numeric option with the numbers a user or a script may pass by
    mistake. Each run ends within 30 s with status 0 (accepted and done), 2 (refused, with a
    message) or 3 (a result flagged), never a panic (101) or a run without end. Values that
    would start long work (offgrid with many plants, a design with no time limit) are
    refused or stopped by the time limit the test passes."""
    (tmp_path / "e.csv").write_text(E_CSV)
    units_system(tmp_path, "")
    for value in ODD_NUMBERS:
        if option == "--time-limit" and value in ("inf", "1e308", "18446744073709551616"):
            continue  # the limit is no limit: the design would run (tested in test_design.py)
        full = [str(a).replace("{tmp}", str(tmp_path)) for a in args]
        arg = f"{option}{value}" if option.endswith((":", ",", "=")) else f"{option}={value}"
        try:
            p = subprocess.run([str(FOPID), *full, arg, "-q"] if full[0] in ("offgrid", "reduce", "design", "simulate")
                               else [str(FOPID), *full, arg],
                               capture_output=True, text=True, timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{' '.join(full)} {arg}: still running after 30 s")
        assert p.returncode in (0, 2, 3), (arg, p.returncode, p.stderr[-2000:])
        assert "panicked" not in p.stderr, (arg, p.stderr[-2000:])
        if p.returncode == 2:
            assert p.stderr.strip(), (arg, "a refusal says why")


def test_a_figure_that_cannot_be_written_is_named(tmp_path):
    """Not a raw BackendError(DrawingError(Os { ... })): the file, then why."""
    (tmp_path / "f" / "step-responses.svg").mkdir(parents=True)
    out = run("figures", "--out", tmp_path / "f", "-q")
    assert out.returncode == 2
    assert f"cannot write {tmp_path / 'f' / 'step-responses.svg'}" in out.stderr, out.stderr
