#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer harnesses (tests/fuzz) with clang, ASan and UBSan (leak detection
# on) and runs each for a fixed number of executions from a seed corpus of shipped files.
# Usage: scripts/fuzz.sh [RUNS_PER_HARNESS] [BUILD_DIR]   (default 20000, build-fuzz);
# FUZZ_JOBS harnesses run at once (default: the number of cores).
# Exit code: 0 when no harness found a crash, a leak or a sanitizer error.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-20000}"
build="${2:-build-fuzz}"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
# -O1 (as the sanitizers' documentation advises) and line tables only: shorter compiles of the
# Eigen- and Ceres-heavy sources than -O2 -g; stack traces keep file:line.
opt_flags=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG")
launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
if ! grep -q '^TWINCAL_BUILD_FUZZERS:BOOL=ON' "$build/CMakeCache.txt" 2>/dev/null; then
  cmake -S . -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "${opt_flags[@]}" \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DTWINCAL_BUILD_FUZZERS=ON \
    -DTWINCAL_WITH_SANITIZERS=ON -DTWINCAL_BUILD_TESTS=OFF -DTWINCAL_BUILD_BENCHMARKS=OFF >/dev/null
fi
harnesses=(urdf dh_yaml scenario measurement_csv model_file journal)
cmake --build "$build" -j "$(nproc)" --target "${harnesses[@]/#/fuzz_}"

# Seed corpora: the shipped robots, scenarios, a measurement log, a model file and a journal
# (its poses: translation 0, identity rotation, column-major doubles).
corpus="$build/fuzz-corpus"
rm -rf "$corpus"
mkdir -p "$corpus"/{urdf,dh_yaml,scenario,measurement_csv,model_file,journal}
cp urdf/*.urdf "$corpus/urdf/"
cp urdf/*.dh.yaml "$corpus/dh_yaml/"
cp scenarios/*.yaml tests/regression/scenarios/*.yaml "$corpus/scenario/" 2>/dev/null || true
# CSV: the first byte picks the joint count (1 + byte % 8): '\x01' is 2 joints.
printf '\x01q1,q2,x,y,z,qw,qx,qy,qz\n0.1,0.2,1,2,0,1,0,0,0\n0.3,-0.4,1.5,0.5,0.1,0.7071,0,0,0.7071\n' \
  >"$corpus/measurement_csv/pose.csv"
printf '\x01q1,q2,x,y,z,sigma_position\n0,0,1,2,3,1e-5\n' >"$corpus/measurement_csv/position.csv"
cp tests/fuzz/seeds/*.model.yaml "$corpus/model_file/"
# Pages of 512 bytes keep the journal (4 pages) well under -max_len.
sqlite3 "$corpus/journal/seed.sqlite" <<'SQL'
PRAGMA page_size = 512;
CREATE TABLE header (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE measurements (idx INTEGER PRIMARY KEY, q BLOB NOT NULL, X_meas_tool BLOB NOT NULL,
  position_only INTEGER NOT NULL, sigma_position REAL NOT NULL, sigma_rotation REAL NOT NULL);
INSERT INTO header VALUES ('format', 'twincal-journal-1'), ('scenario_hash', '0123456789abcdef'),
  ('seed', '3'), ('budget', '10'), ('strategy', 'gp-ucb'), ('pool_size', '4000'),
  ('test_size', '200'), ('scenario_name', 'seed'), ('scenario_text', 'name: seed'),
  ('scenario_path', '/tmp/seed.yaml');
INSERT INTO measurements VALUES (0, zeroblob(16), X'000000000000000000000000000000000000000000000000000000000000F03F000000000000000000000000000000000000000000000000000000000000F03F000000000000000000000000000000000000000000000000000000000000F03F', 0, 1e-5, 1e-4),
  (1, zeroblob(16), X'000000000000000000000000000000000000000000000000000000000000F03F000000000000000000000000000000000000000000000000000000000000F03F000000000000000000000000000000000000000000000000000000000000F03F', 1, 1e-5, 0);
SQL
# Every input that once found a bug (tests/fuzz/regressions/HARNESS_*) is a seed too.
for h in urdf dh_yaml scenario measurement_csv model_file journal; do
  for f in tests/fuzz/regressions/"${h}"_*; do
    if [ -e "$f" ]; then cp "$f" "$corpus/$h/"; fi
  done
done

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp"
# One harness per core at a time (each is single-threaded); a summary line per harness.
run_one() {
  local h="$1" start log verdict execs
  start=$(date +%s)
  log="$build/fuzz_$h.log"
  if "$build/tests/fuzz/fuzz_$h" -runs="$runs" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$build/crash-$h-" "$corpus/$h" >"$log" 2>&1; then
    verdict=ok
  else
    verdict=FAILED
  fi
  execs=$(grep -oE 'Done [0-9]+ runs' "$log" | grep -oE '[0-9]+' || echo "?")
  echo "fuzz_$h: $verdict, $execs executions in $(($(date +%s) - start)) s (log $log)" \
    >"$build/fuzz_$h.summary"
  if [ "$verdict" = FAILED ]; then tail -40 "$log" >>"$build/fuzz_$h.summary"; fi
  [ "$verdict" = ok ]
}
parallel="${FUZZ_JOBS:-$(nproc)}"
pids=()
for h in "${harnesses[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$parallel" ]; do sleep 1; done
  run_one "$h" &
  pids+=($!)
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
for h in "${harnesses[@]}"; do cat "$build/fuzz_$h.summary"; done
exit $status
