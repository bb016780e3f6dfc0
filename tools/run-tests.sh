#!/usr/bin/env bash
# Sets up (tools/setup.sh) and runs every test: the Rust workspace (unit, property and
# cross-crate tests, in release mode: the pipeline tests re-run the reduction and GA) and
# the fmpy tests of the FMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cargo test --release --workspace
if ls tests/python/test_*.py >/dev/null 2>&1; then
  cargo run --release -q --bin fopid -- package --out dist
  .venv/bin/python -m pytest -q tests/python
fi
