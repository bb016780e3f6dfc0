#!/usr/bin/env bash
# Writes every golden file anew from the code, in the order they depend on each other: the
# model descriptions, data/ (the 38 plants' reductions, GA optima and the paper's network;
# the 94-plant training set and the map), figures/, the README's table of the 38, the FMUs,
# results/ (the main job's three scenarios and the off-grid study) and the two examples/.
# The tests that check a golden file name this script when it drifts; `git diff` then shows
# what a change did to the numbers. About 3.5 minutes on 2 cores once built (measured).
#
#   bash tools/bless.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cargo build --release --bin fopid
fopid=target/release/fopid
step() { echo "bless: $*" >&2; }

step "modelDescription/ (from the FMU crates' variable tables)"
WRITE_MODEL_DESCRIPTIONS=1 cargo test --release -q -p fopid-controller-fmu -p test-bench-plant-fmu -p water-heater-fmu -p soptd-estimator-fmu generated_files_are_current

step "data/: reduce, tune, the paper's network; the training set and the map"
"$fopid" reduce -q
"$fopid" tune -q
"$fopid" train --network paper -q
"$fopid" reduce --set training -q
"$fopid" tune --set training -q
"$fopid" train -q

step "figures/ (Figs. 3-10, step responses)"
"$fopid" figures -q

step "README.md's table of the 38 (between its header row and the next blank line)"
"$fopid" table > target/bless-table.md
python3 - <<'EOF'
import pathlib
readme = pathlib.Path("README.md")
table = pathlib.Path("target/bless-table.md").read_text().rstrip("\n").split("\n")
lines = readme.read_text().split("\n")
start = lines.index(table[0])
end = start
while end < len(lines) and lines[end].startswith("|"):
    end += 1
lines[start:end] = table
readme.write_text("\n".join(lines))
EOF

step "dist/ and results/ (the main job's scenarios, the off-grid study)"
"$fopid" package --out dist >/dev/null
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --out results -q
"$fopid" simulate scenarios/paper.toml --compare pid,fopid --runs 50 --out results/runs -q
"$fopid" simulate scenarios/paper-continuous.toml --compare pid,fopid --runs 100 --out results/continuous -q
"$fopid" offgrid -q

step "examples/ (each process file designed, packaged and simulated)"
for example in examples/*.toml; do
  "$fopid" design "$example" --out "${example%.toml}" -q >/dev/null
done
step "examples/water-heater-nonlinear/results/ (the nonlinear heater, scheduled on the flow)"
"$fopid" simulate examples/water-heater-nonlinear/nonlinear.toml --compare pid,fopid --out examples/water-heater-nonlinear/results -q
"$fopid" simulate examples/water-heater-nonlinear/random.toml --compare fixed-pid,pid,fopid --runs 50 \
  --out examples/water-heater-nonlinear/results -q
step "done; git status shows what changed"
