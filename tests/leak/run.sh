#!/usr/bin/env bash
# Valgrind's leak check over repeated instantiate / run / free of both FMU libraries.
# Skips (saying so) where valgrind is not installed; tools/setup.sh installs it.
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! command -v valgrind >/dev/null; then
  echo "leak check: valgrind not installed, skipped"
  exit 0
fi
out=target/leak
mkdir -p "$out"
cc -O1 -g -Wall -Werror -o "$out/leak" tests/leak/leak.c -ldl
data="file://$(pwd)/data"
guid() { sed -n 's/.*guid="\([^"]*\)".*/\1/p' "modelDescription/$1.xml" | head -n 1; }
for pair in "FopidController:fopid_controller" "TestBenchPlant:test_bench_plant"; do
  model=${pair%%:*}; lib=${pair##*:}
  valgrind -q --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect --error-exitcode=1 \
    "$out/leak" "target/release/lib$lib.so" "$(guid "$model")" "$data"
done
echo "leak check: no definite or indirect leaks"
