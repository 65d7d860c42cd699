#!/bin/bash
# Sets up coop (packages + Release build), runs every test tier, then builds the unit tests
# with AddressSanitizer + UndefinedBehaviorSanitizer and runs them again.
#
#   launch_scripts/run_tests.sh            # everything
#   COOP_SKIP_SANITIZERS=1 launch_scripts/run_tests.sh
# Tiers (ctest labels): unit (no DDS), dds (in-process DDS), process (real processes),
# netns (network namespaces, root), bench (short benchmark smoke runs), lint (clang-format).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${COOP_BUILD_DIR:-$ROOT/build}
ASAN_BUILD=${COOP_ASAN_BUILD_DIR:-$ROOT/build-asan}
JOBS=${COOP_JOBS:-$(nproc)}

"$ROOT/launch_scripts/setup.sh"

# Fast DDS segments left by earlier killed runs must not disturb the process tests.
fastdds shm clean >/dev/null 2>&1 || true

echo "== coop tests (Release)"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" --timeout 300

if [ -z "${COOP_SKIP_SANITIZERS:-}" ]; then
  echo "== coop unit tests under ASan + UBSan"
  if [ ! -f "$ASAN_BUILD/CMakeCache.txt" ]; then
    # -O1 and line tables only (-g1): what ASan recommends, and much quicker to build than -O2 -g.
    cmake -S "$ROOT" -B "$ASAN_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOOP_SANITIZE=ON \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
      -DCOOP_BUILD_BENCHMARKS=OFF
  fi
  cmake --build "$ASAN_BUILD" -j "$JOBS" --target coop_unit_tests
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$ASAN_BUILD" -L unit --output-on-failure -j "$JOBS"
fi
echo "== coop: all tests passed"
