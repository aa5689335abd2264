#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Makes `import twincal` work for the Python the build's module is for (Debian's
# /usr/bin/python3 unless configured otherwise): writes twincal.pth, which points at
# BUILD_DIR/python, into that Python's site-packages folder (root: the system one,
# /usr/local/lib/python3.X/dist-packages; otherwise the user's). Usage:
# scripts/install_python.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="$(realpath "${1:-build}")"
python="$(sed -n 's/^Python_EXECUTABLE:[A-Z]*=//p' "$build/CMakeCache.txt")"
[ -n "$python" ] || { echo "install_python: no Python_EXECUTABLE in $build/CMakeCache.txt" >&2; exit 2; }
ls "$build"/python/twincal*.so >/dev/null 2>&1 ||
  { echo "install_python: no module in $build/python (cmake --build $build --target twincal_python)" >&2; exit 2; }
if [ "$(id -u)" -eq 0 ]; then
  site="$("$python" -c 'import sysconfig; print(sysconfig.get_path("purelib"))')"
else
  site="$("$python" -m site --user-site)"
fi
mkdir -p "$site"
echo "$build/python" >"$site/twincal.pth"
"$python" -c 'import twincal; print("install_python: import twincal works for", __import__("sys").executable, "(twincal", twincal.__version__ + ")")'
