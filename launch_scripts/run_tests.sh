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

# The sanitizer build compiles while the Release tests run, at SCHED_IDLE: it takes only the CPU
# time they leave idle (the timing-sensitive tests run one at a time, so one core mostly is), and
# a waking test preempts it at once. On this 2-core machine that hides 2.5-3.5 of its 5.6 min.
asan_pid=""
asan_log=""
stop_asan_build() {
  if [ -n "$asan_pid" ] && kill -0 "$asan_pid" 2>/dev/null; then
    kill -- -"$asan_pid" 2>/dev/null || kill "$asan_pid" 2>/dev/null || true
  fi
}
trap stop_asan_build EXIT
if [ -z "${COOP_SKIP_SANITIZERS:-}" ]; then
  if [ ! -f "$ASAN_BUILD/CMakeCache.txt" ]; then
    # -O1 and line tables only (-g1): what ASan recommends, and much quicker to build than -O2 -g.
    cmake -S "$ROOT" -B "$ASAN_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOOP_SANITIZE=ON \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
      -DCOOP_BUILD_BENCHMARKS=OFF >/dev/null
  fi
  asan_log="$ASAN_BUILD/coop_unit_tests_build.log"
  idle=()
  if command -v chrt >/dev/null 2>&1 && chrt --idle 0 true 2>/dev/null; then
    idle=(chrt --idle 0)
  else
    idle=(nice -n 19)
  fi
  echo "== coop unit tests under ASan + UBSan: building in the background (${idle[*]}; log $asan_log)"
  # setsid: its own process group, so that an early exit stops the whole build (-w: the job ends
  # with the build, should setsid have to fork).
  setsid -w "${idle[@]}" cmake --build "$ASAN_BUILD" -j "$JOBS" --target coop_unit_tests \
    >"$asan_log" 2>&1 &
  asan_pid=$!
fi

# Fast DDS segments left by earlier killed runs must not disturb the process tests.
fastdds shm clean >/dev/null 2>&1 || true
# So must their ports: `fastdds shm clean` leaves the port files, and a port reused from a dead
# process can start a test's agent deaf or late (README "Faults"). While no process maps Fast DDS
# shared memory (no team runs on this machine), they and coop's participant-id locks go, so that
# the run's agents claim fresh ids; the tests then cycle through a domain's 120 ids about once.
if ! grep -qs '/dev/shm/fastrtps_' /proc/[0-9]*/maps; then
  find /dev/shm -maxdepth 1 \( -name 'fastrtps_port*' -o -name 'sem.fastrtps_port*' \
    -o -name 'coop_participant_d*.lock' \) -delete 2>/dev/null || true
else
  echo "== /dev/shm: Fast DDS ports left as they are (a process on this machine uses them)"
fi

echo "== coop tests (Release)"
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" --timeout 300

if [ -n "$asan_pid" ]; then
  echo "== coop unit tests under ASan + UBSan"
  waited=$SECONDS
  if ! wait "$asan_pid"; then
    asan_pid=""
    tail -n 60 "$asan_log" >&2
    echo "coop tests: the ASan + UBSan build failed (whole log: $asan_log)" >&2
    exit 1
  fi
  asan_pid=""
  echo "ASan + UBSan build ready ($((SECONDS - waited)) s waited for it after the Release tests)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$ASAN_BUILD" -L unit --output-on-failure -j "$JOBS"
fi
echo "== coop: all tests passed"
