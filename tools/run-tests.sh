#!/usr/bin/env bash
# Sets up (tools/setup.sh) and runs every test: builds the FMUs (fopid package), then the
# Rust workspace in release mode (unit, property, cross-crate tests: the pipeline tests
# re-run the reduction and the GA), valgrind's leak check of the FMU libraries, and the
# fmpy tests of the FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
echo "building fopid and the FMUs in release mode (a first build takes about 2 minutes on 2 cores; cargo shows its progress)"
cargo build --release --bin fopid
target/release/fopid package --out dist
cargo test --release --workspace -- --include-ignored
bash tests/leak/run.sh
.venv/bin/python -m pytest -q tests/python
