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
# -O1 (as the sanitizers' documentation advises) and line tables only: shorter compiles of the
# Eigen- and Ceres-heavy sources than -O2 -g; stack traces keep file:line.
opt_flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG")
launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# CPU seconds (user + system) of the finished child processes so far, into variable $1: with
# the wall time, what a step takes on an idle machine (CPU / cores for the parallel steps).
# `times` runs in this shell: in a pipe or $(...) it would report a fresh subshell's zeros.
cpu_file="$(mktemp)"
trap 'rm -f "$cpu_file"' EXIT
cpu_now() {
  times >"$cpu_file"
  printf -v "$1" '%s' "$(tail -1 "$cpu_file" | awk '{ t = 0; for (i = 1; i <= 2; i++) {
    split($i, a, /[ms]/); t += a[1] * 60 + a[2] } printf "%d", t }')"
}
t0=$(date +%s)
cmake -S . -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "${opt_flags[@]}" \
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
cpu_now c1
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp"
ctest --test-dir "$build" --output-on-failure -j "$jobs" -R "$unit|^badinput_cli$"
t2=$(date +%s)
cpu_now c2
bash scripts/fuzz.sh "$runs" "$build"
t3=$(date +%s)
cpu_now c3
echo "sanitize: build $((t1 - t0)) s (cpu $c1 s), unit + badinput tests $((t2 - t1)) s" \
  "(cpu $((c2 - c1)) s), fuzz $((t3 - t2)) s (cpu $((c3 - c2)) s)"
