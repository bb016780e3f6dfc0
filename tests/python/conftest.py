"""Shared fixtures of the fmpy tests: the packaged FMUs, the fopid CLI, a capturing logger."""

import json
import pathlib
import shutil
import subprocess
import tempfile
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIST = ROOT / "dist"
FOPID = ROOT / "target" / "release" / "fopid"


def fmu_path(name):
    path = DIST / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `fopid package` (tools/run-tests.sh does)")
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu():
    return fmu_path("TestBenchPlant")


@pytest.fixture(scope="session")
def controller_fmu():
    return fmu_path("FopidController")


def designed_water_heater():
    """examples/water-heater/ as `fopid design` writes it now (its FMUs are not shipped):
    designed again when its controller FMU is missing or older than the fopid binary."""
    folder = ROOT / "examples" / "water-heater"
    controller = folder / "FopidController.fmu"
    if not controller.exists() or controller.stat().st_mtime < FOPID.stat().st_mtime:
        # From the repository's root with relative paths, as tools/bless.sh runs it: the
        # report records the paths it was given, and the shipped one has these.
        p = subprocess.run([str(FOPID), "design", "examples/water-heater.toml", "--out", "examples/water-heater",
                            "-q"], capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 0, p.stderr
    return folder


def fopid(*args):
    """Runs the fopid CLI and returns its stdout."""
    out = subprocess.run([str(FOPID), *args], check=True, capture_output=True, text=True)
    return out.stdout


def fopid_json(*args):
    return json.loads(fopid(*args, "--json"))


# fmpy's logger proxy (fmpy.logging.addLoggerProxy) keeps the Python logger it wraps in one
# global of its C library, shared by every callbacks struct it was added to, fmpy's own
# defaultCallbacks included. A freed logger there crashes the next FMU that logs through
# any of them, so every logger a Messages made is kept for the life of the process.
_LOGGERS = []


class Messages:
    """An fmi2CallbackFunctions whose logger keeps every message (formatted by fmpy's proxy)."""

    def __init__(self):
        self.records = []
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        _LOGGERS.append(self._logger)
        self.callbacks.logger = self._logger
        # FMI 2.0 requires the memory functions too (the FMUs refuse a struct without them).
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(self.callbacks))

    def _log(self, env, name, status, category, message):
        self.records.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.records)


class Slave:
    """An extracted FMU with its value references by name, and an FMU2Slave on it."""

    def __init__(self, path, name="instance", logging_on=False):
        self.dir = tempfile.mkdtemp(prefix="fopid-test-")
        extract(path, self.dir)
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = Messages()
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.logging_on = logging_on

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.messages.callbacks, loggingOn=self.logging_on)
        return self

    def initialize(self, reals=None, integers=None, booleans=None, start=0.0):
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        for name, v in (reals or {}).items():
            self.fmu.setReal([self.vr[name]], [v])
        for name, v in (integers or {}).items():
            self.fmu.setInteger([self.vr[name]], [v])
        for name, v in (booleans or {}).items():
            self.fmu.setBoolean([self.vr[name]], [v])
        self.fmu.exitInitializationMode()
        return self

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def set(self, name, value):
        self.fmu.setReal([self.vr[name]], [value])

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)
