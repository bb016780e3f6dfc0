"""Issue 19's divergence target, asserted: 100 seeds each of the paper's grid and continuous
scenario scheduled by identification (scenarios/paper-identified.toml, the variants of
identified_runs.py), with and without noise of sd 0.01 on the measured y, PID and FOPID. No
realization diverges: every run ends with exit status 0, the master's divergence test (a
non-finite or |e| > 1e3 error, a growing error envelope, or an error swung 3 times the loop's
scale away and not decaying) flagging no segment. The ITAE ratios against the oracle are
reported in the README ("Identified scheduling, measured"), not asserted here: they need the
oracle's 400 runs too. About 27 minutes on 2 cores (IDENTIFIED_SEEDS=N runs N seeds a row)."""

import os
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

import identified_runs as ir
from conftest import FOPID, fmu_path

SEEDS = int(os.environ.get("IDENTIFIED_SEEDS", "100"))


@pytest.mark.parametrize("plants,noise", [("grid", 0.0), ("grid", 0.01), ("continuous", 0.0), ("continuous", 0.01)])
def test_no_identified_realization_diverges(plants, noise, tmp_path):
    fmu_path("SoptdEstimator")

    def one(seed):
        system = ir.variant(plants, noise, False, seed, tmp_path, "paper")
        out = tmp_path / f"seed-{seed}"
        p = subprocess.run([str(FOPID), "simulate", system, "--compare", "pid,fopid", "--seed", str(seed),
                            "--out", out, "-q"], capture_output=True, text=True)
        return seed, p.returncode, p.stderr[-500:]

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(one, range(1, SEEDS + 1)))
    failed = [(seed, status, err) for seed, status, err in results if status != 0]
    print(f"identified {plants}, noise {noise}: {len(failed)} of {SEEDS} realizations flagged")
    assert not failed, f"identified {plants}, noise {noise}: {failed}"
