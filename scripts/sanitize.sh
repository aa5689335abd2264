#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The sanitizer pass of CI: one clang build with ASan + UBSan (leak detection on) and the
# libFuzzer harnesses, then the unit tests and the bad-input suite under it, then a short
# fuzz pass. Usage: scripts/sanitize.sh [FUZZ_RUNS_PER_HARNESS] [BUILD_DIR]
# (default 20000, build-asan). Prints the time of each step.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-20000}"
build="${2:-build-asan}"
jobs="$(nproc)"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
t0=$(date +%s)
cmake -S . -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DTWINCAL_WITH_SANITIZERS=ON \
  -DTWINCAL_BUILD_FUZZERS=ON -DTWINCAL_BUILD_TESTS=ON -DTWINCAL_BUILD_BENCHMARKS=OFF >/dev/null
# The unit tests (kinematics, calib, the app's scenario and journal readers, the mesh loader
# and safety checker), the executable for the bad-input suite, and the harnesses.
unit='^(kinematics_|calib_|app_scenario_test|app_journal_test|twin_mesh_loader_test|twin_safety_checker_test)'
targets=(twincal $(ctest --test-dir "$build" -N 2>/dev/null | grep -oE 'Test +#[0-9]+: [A-Za-z0-9_]+' |
  awk '{print $3}' | grep -E "$unit" || true))
targets+=(fuzz_urdf fuzz_dh_yaml fuzz_scenario fuzz_measurement_csv fuzz_model_file fuzz_journal)
cmake --build "$build" -j "$jobs" --target "${targets[@]}"
t1=$(date +%s)
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp"
ctest --test-dir "$build" --output-on-failure -j "$jobs" -R "$unit|^badinput_cli$"
t2=$(date +%s)
bash scripts/fuzz.sh "$runs" "$build"
t3=$(date +%s)
echo "sanitize: build $((t1 - t0)) s, unit + badinput tests $((t2 - t1)) s, fuzz $((t3 - t2)) s"
