#!/usr/bin/env bash
# galpy beside `barflow bench orbits`: makes a venv under /tmp, installs galpy from PyPI, runs
# bench/galpy_orbits.py (JSON on stdout). N_FERRERS / PERIODS_FERRERS set how much of the slow
# pure-Python Ferrers run is timed (it is scaled to 200 orbits x 10 bar periods).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${GALPY_VENV:-/tmp/galpy-venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import galpy" 2>/dev/null; then
    "$venv/bin/pip" install --quiet galpy
fi
exec "$venv/bin/python" "$here/galpy_orbits.py" "$@"
