#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: set up, build, and run twincal on a shipped arm.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build=build
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$(nproc)" --target twincal
# The Python module (when pybind11 is installed), then `import twincal` for python3.
if grep -q '^TWINCAL_BUILD_PYTHON:BOOL=ON' "$build/CMakeCache.txt"; then
  cmake --build "$build" -j "$(nproc)" --target twincal_python
  bash scripts/install_python.sh "$build"
fi
echo "twincal fk: nominal tool pose of the 7-DOF Barrett WAM (urdf/wam7.urdf)"
"$build/app/twincal" fk --robot urdf/wam7.urdf --q "0.1 0.5 -0.2 1.2 0.3 -0.4 0.5"
echo
echo "twincal run: twin-in-the-loop GP-UCB calibration of the 2R arm (scenarios/planar2r.yaml)"
out="runs/main_job-planar2r-$(date +%Y%m%d-%H%M%S)"
"$build/app/twincal" run scenarios/planar2r.yaml --out "$out"
echo "results: $out/results.json, curve.csv, line.csv, errors.csv; plots: $out/*.png; page: $out/report.html"
