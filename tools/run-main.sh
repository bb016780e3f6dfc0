#!/usr/bin/env bash
# Sets up and runs the main job: the paper's scheduling scenario (scenarios/paper.toml) on the
# two FMUs, PID against FOPID on the same random realization, then the same comparison over
# 50 realizations, and over 100 realizations with plants anywhere in each family's range.
# Leaves results/paper.svg (Figs. 11-12), results/paper-{pid,fopid}.csv,
# results/paper-metrics.json, results/runs/paper-metrics.json (the distribution) and
# results/continuous/paper-continuous-metrics.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
echo "building fopid and the FMUs in release mode (a first build takes about 2 minutes on 2 cores; cargo shows its progress)"
cargo build --release --bin fopid
fopid=target/release/fopid
"$fopid" package --out dist >/dev/null
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --out results
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --runs 50 --out results/runs
"$fopid" simulate scenarios/paper-continuous.toml --compare pid,fopid --runs 100 --out results/continuous
