#!/usr/bin/env bash
# Sets up and runs the main job on the data the repo ships.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cargo build --release -q --bin fopid
fopid=target/release/fopid
"$fopid" evaluate --plant P2:0.35 --controller rbf-fopid
"$fopid" evaluate --plant P2:0.35 --controller rbf-pid
"$fopid" figures --out figures
