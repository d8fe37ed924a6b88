#!/usr/bin/env bash
# Builds libafm and runs the whole test suite with CTest.
#   scripts/test.sh              Release build in build/
#   scripts/test.sh --sanitize   ASan+UBSan build in build-asan/ (tests only)
# Tests that read ../shared (thesis tables, real instrument files) report themselves
# skipped where it is absent; with CI=true they fail instead.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${AFM_JOBS:-$(nproc)}
# Under CI warnings are errors (Release build; the sanitizer build only looks for bugs);
# locally the build of the README's first command is reused.
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
if [ "${1:-}" = "--sanitize" ]; then
  dir=build-asan
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS="-O1 -g" \
        -DAFM_SANITIZE=ON -DAFM_BUILD_BENCHMARKS=OFF -DAFM_WERROR=OFF >/dev/null
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  dir=build
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DAFM_WERROR=$werror >/dev/null
fi
cmake --build "$dir" -j"$jobs"
ctest --test-dir "$dir" --output-on-failure -j"$jobs"
