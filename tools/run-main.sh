#!/usr/bin/env bash
# Sets up and runs the main job: the paper's scheduling scenario (scenarios/paper.toml) on the
# two FMUs, PID against FOPID on the same random realization, then the same comparison over
# 50 realizations. Leaves results/paper.svg (Figs. 11-12), results/paper-{pid,fopid}.csv,
# results/paper-metrics.json, and results/runs/paper-metrics.json (the distribution).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cargo build --release -q --bin fopid
fopid=target/release/fopid
"$fopid" package --out dist >/dev/null
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --out results
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --runs 50 --out results/runs
