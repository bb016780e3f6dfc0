"""The controller's performance monitor (`monitor` = true) over the paper's healthy scenarios:
100 seeds each of the grid and the continuous scenario, PID and FOPID. No loop diverges and
the monitor fires in at most 1 % of the segments (a false alarm: these loops are healthy).
Its other half, acting before a wrongly modelled loop goes unstable, is tested in the
controller's crate (`the_monitor_acts_before_a_wrong_model_destabilizes_the_loop`)."""

import csv
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

from conftest import DIST, FOPID, ROOT, fmu_path

SEEDS = 100


def with_monitor(source, target):
    """The scenario file with the monitor on, its alarm recorded, the FMUs by absolute path."""
    text = source.read_text()
    start = "start = { controllerType = 1, scheduling = true, bumpless = false }"
    assert start in text
    text = text.replace(start, start[:-2] + ", monitor = true }")
    record = '"controller.inDomain", "controller.fallback", "controller.Ms",'
    assert record in text
    text = text.replace(record, record + ' "controller.monitorAlarm",')
    text = text.replace('"../dist/', f'"{DIST}/')
    target.write_text(text)
    return target


def alarms_in(path):
    """(segments, segments in which an alarm starts): a segment runs from one set-point change
    (and plant switch) to the next."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    bounds = [0] + [k for k in range(1, len(rows)) if rows[k]["controller.r"] != rows[k - 1]["controller.r"]]
    bounds.append(len(rows))
    fired = 0
    for a, b in zip(bounds, bounds[1:]):
        if any(rows[k]["controller.monitorAlarm"] == "1" and rows[k - 1]["controller.monitorAlarm"] == "0"
               for k in range(max(a, 1), b)):
            fired += 1
    return len(bounds) - 1, fired


@pytest.mark.parametrize("scenario", ["paper", "paper-continuous"])
def test_the_monitor_rarely_fires_on_healthy_loops(scenario, tmp_path):
    fmu_path("FopidController")
    system = with_monitor(ROOT / "scenarios" / f"{scenario}.toml", tmp_path / f"{scenario}.toml")

    def one(seed):
        out = tmp_path / f"seed-{seed}"
        p = subprocess.run([str(FOPID), "simulate", system, "--compare", "pid,fopid", "--seed", str(seed),
                            "--out", out, "-q"], capture_output=True, text=True)
        assert p.returncode == 0, (seed, p.stdout[-2000:], p.stderr[-2000:])
        return [alarms_in(out / f"{scenario}-{c}.csv") for c in ("pid", "fopid")]

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(one, range(1, SEEDS + 1)))
    for i, controller in enumerate(("pid", "fopid")):
        segments = sum(r[i][0] for r in results)
        fired = sum(r[i][1] for r in results)
        print(f"{scenario} {controller}: the monitor fired in {fired} of {segments} segments")
        assert segments > 5 * SEEDS
        assert fired <= 0.01 * segments, f"{scenario} {controller}: {fired} false alarms in {segments} segments"
