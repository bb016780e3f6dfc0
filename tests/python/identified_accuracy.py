"""Identification on its own after each plant switch of the identified paper scenario
(scenarios/paper-identified.toml): per family of the process switched to, the time from the
switch until the estimator first publishes a model from the new data (`valid`), and until
its gain K and its residence time L + tau1 + tau2 are within 10 % of eq. 1's reduction of
the new process (the plant's own model outputs, recorded beside) and stay there to the
segment's end. The test bench's gains are all about 1, so K within 10 % is nearly given; the
residence time is the telling figure. Segments whose estimate never gets there count as not reached.
And the accuracy that matters: eq. 8's J on the full process of the controller the estimate
held at the segment's end schedules (the map's PID and FOPID, supervisor on, `fopid evaluate`)
over that of the controller eq. 1's reduction schedules.

    python tests/python/identified_accuracy.py SEEDS [grid|continuous] [noise-sd]

prints two Markdown tables (median and 90th percentile over the segments, and how many
reached; the J ratio's median and 90th percentile, and how many are within 10 %)."""

import csv
import functools
import json
import math
import pathlib
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

from identified_runs import FOPID, quantile, variant

NAMES = {1: "P1", 2: "P2", 3: "P3", 4: "P4"}


def segments(path):
    """(family, switch time, time to valid, time to K within 10 %, time to residence time
    within 10 %) per segment after a switch; None where not reached."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    bounds = [k for k in range(1, len(rows)) if rows[k]["controller.r"] != rows[k - 1]["controller.r"]]
    bounds.append(len(rows))
    out = []
    for a, b in zip(bounds, bounds[1:]):
        t0 = float(rows[a]["time"])
        model = lambda r: tuple(r[f"estimator.{n}"] for n in ("K", "L", "tau1", "tau2"))  # noqa: E731
        # A publication from the new data: valid, and a model other than the one held at the
        # switch (which was valid for the process before).
        valid = next((float(rows[k]["time"]) - t0 for k in range(a, b)
                      if rows[k]["estimator.valid"] == "1" and model(rows[k]) != model(rows[a - 1])), None)

        def settled(within):
            last_bad = None
            for k in range(a, b):
                if not within(rows[k]):
                    last_bad = k
            if last_bad is None:
                return 0.0
            if last_bad + 1 >= b:
                return None
            return float(rows[last_bad + 1]["time"]) - t0

        def tar(r, who):
            return float(r[f"{who}.L"]) + float(r[f"{who}.tau1"]) + float(r[f"{who}.tau2"])

        k_time = settled(lambda r: abs(float(r["estimator.K"]) / float(r["plant.K"]) - 1) <= 0.1)
        t_time = settled(lambda r: abs(tar(r, "estimator") / tar(r, "plant") - 1) <= 0.1)
        end = rows[b - 1]
        plant = f"P{int(float(end['plant.family']))}:{float(end['plant.plantParameter']):.12g}"
        estimate = ",".join(f"{float(x):.12g}" for x in model(end))
        out.append((int(float(rows[a]["plant.family"])), t0, valid, k_time, t_time, plant, estimate))
    return out


def evaluate(*args):
    p = subprocess.run([str(FOPID), "evaluate", "--json", *args], capture_output=True, text=True)
    if p.returncode not in (0, 3):
        raise RuntimeError(f"fopid evaluate {' '.join(args)}: {p.stderr}")
    return json.loads(p.stdout)


def j_full(report):
    return math.inf if report["diverged_full"] or not math.isfinite(report["J_full"]) else report["J_full"]


@functools.lru_cache(maxsize=None)
def oracle_j(plant, controller):
    """J on the full process `plant` of `controller` scheduled on eq. 1's reduction of it
    (the grid repeats its 38 plants: evaluated once each)."""
    return j_full(evaluate("--plant", plant, "--controller", controller))


def j_ratio(plant, estimate, controller):
    """J on the full process `plant` of `controller` (rbf-pid, rbf-fopid) scheduled on the
    SOPTD `estimate`, over J of it scheduled on eq. 1's reduction of the plant."""
    p = evaluate("--soptd", estimate, "--controller", controller)["params"]
    explicit = ",".join(f"{p[n]:.17g}" for n in ("Kp", "Ki", "Kd", "lambda", "mu"))
    scheduled = j_full(evaluate("--plant", plant, "--controller", explicit))
    return scheduled / oracle_j(plant, controller)


def one(seed, plants, noise, folder):
    system = variant(plants, noise, False, seed, folder)
    out = folder / f"acc-{seed}"
    subprocess.run([str(FOPID), "simulate", system, "--compare", "pid", "--seed", str(seed), "--out", out, "-q"],
                   capture_output=True, text=True)
    return segments(out / f"{system.stem}-pid.csv")


def cell(values):
    reached = [v for v in values if v is not None]
    if not reached:
        return f"- (0/{len(values)})"
    return f"{quantile(reached, 0.5):.1f} / {quantile(reached, 0.9):.1f} ({len(reached)}/{len(values)})"


def main():
    seeds = int(sys.argv[1])
    plants = sys.argv[2] if len(sys.argv) > 2 else "grid"
    noise = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    with tempfile.TemporaryDirectory() as d:
        folder = pathlib.Path(d)
        with ThreadPoolExecutor(max_workers=2) as pool:
            results = [s for r in pool.map(lambda s: one(s, plants, noise, folder), range(1, seeds + 1)) for s in r]
    print(f"{plants}, noise sd {noise}, {seeds} seeds (PID); seconds after the switch, median / p90 (reached/segments):\n")
    print("| switched to | valid | K within 10 % | L + tau1 + tau2 within 10 % |")
    print("|---|---|---|---|")
    for family in (1, 2, 3, 4):
        seg = [s for s in results if s[0] == family]
        print(f"| {NAMES[family]} | {cell([s[2] for s in seg])} | {cell([s[3] for s in seg])} | {cell([s[4] for s in seg])} |")
    with ThreadPoolExecutor(max_workers=2) as pool:
        ratios = {c: list(pool.map(lambda s: j_ratio(s[5], s[6], c), results)) for c in ("rbf-pid", "rbf-fopid")}
    print("\nJ (eq. 8, full process) of the controller scheduled on the estimate at the segment's end over")
    print("J of the one scheduled on eq. 1's reduction: median / p90 (segments within 10 %):\n")
    print("| switched to | PID | FOPID |")
    print("|---|---|---|")

    def j_cell(values):
        return f"{quantile(values, 0.5):.3f} / {quantile(values, 0.9):.3g} ({sum(v <= 1.1 for v in values)}/{len(values)})"

    for family in (1, 2, 3, 4):
        index = [i for i, s in enumerate(results) if s[0] == family]
        print(f"| {NAMES[family]} | {j_cell([ratios['rbf-pid'][i] for i in index])} | "
              f"{j_cell([ratios['rbf-fopid'][i] for i in index])} |")


if __name__ == "__main__":
    main()
