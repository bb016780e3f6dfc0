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
# The libraries as shipped: taken out of dist/*.fmu (fopid package writes them, from the
# builds tools/build.rs embeds).
for model in FopidController TestBenchPlant WaterHeater SoptdEstimator; do
  python3 -c "import sys, zipfile; open(sys.argv[3], 'wb').write(zipfile.ZipFile(sys.argv[1]).read(sys.argv[2]))" \
    "dist/$model.fmu" "binaries/linux64/$model.so" "$out/$model.so"
  valgrind -q --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect --error-exitcode=1 \
    "$out/leak" "$out/$model.so" "$(guid "$model")" "$data"
done
echo "leak check: no definite or indirect leaks"
