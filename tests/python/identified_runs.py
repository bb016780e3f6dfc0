"""The paper's scenario with the model identified on line (scenarios/paper-identified.toml)
against the same scenario with the plant's own model (the oracle), seed by seed: per segment,
ITAE identified / ITAE oracle, for PID and FOPID, with and without measurement noise.

    python tests/python/identified_runs.py SEEDS [grid|continuous] [noise-sd] [same|paper]

prints one JSON object: the ratios' median and 95th percentile, the runs that diverged. The
oracle is the same scenario with the plant's model connected instead of the estimator's
(`same`: bumpless and the monitor on, as the identified run), or the paper's scenario as
scenarios/paper.toml runs it (`paper`: neither)."""

import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROOT = pathlib.Path(__file__).resolve().parents[2]
FOPID = ROOT / "target" / "release" / "fopid"


def variant(plants, noise, oracle, seed, folder, baseline="same"):
    """The scenario file for one run: identified or oracle, grid or continuous, noise or not."""
    # IDENTIFIED_SCENARIO: another identified scenario file (settings tried against the shipped).
    identified = pathlib.Path(os.environ.get("IDENTIFIED_SCENARIO", ROOT / "scenarios" / "paper-identified.toml"))
    text = (ROOT / "scenarios" / "paper.toml" if oracle and baseline == "paper" else identified).read_text()
    text = text.replace('"../dist/', f'"{ROOT}/dist/')
    if plants == "continuous":
        text = text.replace('plants = "grid"', 'plants = "continuous"')
    if oracle:
        # The plant's own model to the controller, the estimator left unconnected.
        for name in ("K", "L", "tau1", "tau2"):
            text = text.replace(f'from = "estimator.{name}"', f'from = "plant.{name}"')
    if noise > 0:
        text = text.replace("[scenario]", f'[noise]\n"plant.y" = {{ sd = {noise}, seed = {seed} }}\n\n[scenario]')
    path = folder / f"{'oracle' if oracle else 'identified'}-{seed}.toml"
    path.write_text(text)
    return path


def segments_itae(path):
    """(family, ITAE) of each segment (from one set-point change to the next, time from its
    start; the family of the process it runs)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out, start, acc, family = [], 0.0, 0.0, int(float(rows[0]["plant.family"]))
    for k in range(1, len(rows)):
        t = float(rows[k]["time"])
        r = float(rows[k]["controller.r"])
        if r != float(rows[k - 1]["controller.r"]):
            out.append((family, acc))
            start, acc, family = float(rows[k - 1]["time"]), 0.0, int(float(rows[k]["plant.family"]))
        dt = t - float(rows[k - 1]["time"])
        acc += (t - start) * abs(r - float(rows[k]["plant.y"])) * dt
    out.append((family, acc))
    return out


def one(seed, plants, noise, folder, baseline):
    result = {}
    for oracle in (False, True):
        system = variant(plants, noise, oracle, seed, folder, baseline)
        out = folder / f"out-{seed}-{oracle}"
        p = subprocess.run([str(FOPID), "simulate", system, "--compare", "pid,fopid", "--seed", str(seed),
                            "--out", out, "-q"], capture_output=True, text=True)
        stem = system.stem
        result[oracle] = {c: segments_itae(out / f"{stem}-{c}.csv") for c in ("pid", "fopid")}
        result[(oracle, "status")] = p.returncode
    return seed, result


def quantile(xs, q):
    xs = sorted(xs)
    i = q * (len(xs) - 1)
    lo = int(i)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (i - lo) * (xs[hi] - xs[lo])


def main():
    seeds = int(sys.argv[1])
    plants = sys.argv[2] if len(sys.argv) > 2 else "grid"
    noise = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    baseline = sys.argv[4] if len(sys.argv) > 4 else "same"
    with tempfile.TemporaryDirectory() as d:
        folder = pathlib.Path(d)
        with ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(lambda s: one(s, plants, noise, folder, baseline), range(1, seeds + 1)))
    summary = {"seeds": seeds, "plants": plants, "noise": noise, "oracle": baseline}
    for c in ("pid", "fopid"):
        ratios, worst, by_family = [], [], {}
        for seed, r in results:
            pairs = [(fa, a / b if b > 0 else float("inf")) for (fa, a), (_, b) in zip(r[False][c], r[True][c])]
            ratios.extend(x for _, x in pairs)
            for fa, x in pairs:
                by_family.setdefault(f"P{fa}", []).append(x)
            worst.append((max(x for _, x in pairs), seed))
        summary[c] = {
            "segments": len(ratios),
            "median": quantile(ratios, 0.5),
            "p95": quantile(ratios, 0.95),
            "median_by_family": {f: quantile(v, 0.5) for f, v in sorted(by_family.items())},
            "worst": sorted(worst)[-3:],
        }
    summary["exit_status_identified"] = {str(s): r[(False, "status")] for s, r in results if r[(False, "status")] != 0}
    summary["exit_status_oracle"] = {str(s): r[(True, "status")] for s, r in results if r[(True, "status")] != 0}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
