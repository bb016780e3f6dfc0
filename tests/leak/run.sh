#!/usr/bin/env bash
# Valgrind's leak check over repeated instantiate / run / free of every FMU library.
# Fails when valgrind is missing (tools/setup.sh installs it), so a passed check always ran;
# FOPID_SKIP_LEAK_CHECK=1 skips it on purpose, and says so.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${FOPID_SKIP_LEAK_CHECK:-}" = "1" ]; then
  echo "leak check: SKIPPED (FOPID_SKIP_LEAK_CHECK=1)"
  exit 0
fi
if ! command -v valgrind >/dev/null; then
  echo "leak check: valgrind is not installed; run tools/setup.sh (or set FOPID_SKIP_LEAK_CHECK=1 to skip on purpose)" >&2
  exit 1
fi
out=target/leak
mkdir -p "$out"
cc -O1 -g -Wall -Werror -o "$out/leak" tests/leak/leak.c -ldl
data="file://$(pwd)/data"
guid() { sed -n 's/.*guid="\([^"]*\)".*/\1/p' "modelDescription/$1.xml" | head -n 1; }
for pair in "FopidController:fopid_controller_fmu" "TestBenchPlant:test_bench_plant_fmu" "WaterHeater:water_heater_fmu"; do
  model=${pair%%:*}; lib=${pair##*:}
  valgrind -q --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect --error-exitcode=1 \
    "$out/leak" "target/release/lib$lib.so" "$(guid "$model")" "$data"
done
echo "leak check: no definite or indirect leaks"
