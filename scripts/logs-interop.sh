#!/usr/bin/env bash
# Logs as real loggers write them (issue 18): see scripts/logs_interop.py for the checks.
# Makes (once) a virtual environment outside the clone with asammdf, cantools and python-can at
# pinned versions, builds `wheeldiag`, and runs the checks; exits non-zero on any mismatch (or
# a check running over 5 minutes). Prints SKIPPED and exits 0 only if pip cannot install the
# packages (PyPI unreachable), unless LOGS_INTEROP_REQUIRED=1. Environment: LOGS_VENV (default
# /var/tmp/wheeldiag-logs-venv), CARGO_TARGET_DIR (default /var/tmp/wheeldiag-target).
#
#   scripts/logs-interop.sh                      # the checks
#   scripts/logs-interop.sh --write-fixtures DIR # regenerate the multi-group MDF4 fixtures
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${LOGS_VENV:-/var/tmp/wheeldiag-logs-venv}"
PINS=("asammdf==8.8.28" "cantools==45.1.0" "python-can==4.6.1")
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac

have_venv() {
    "$VENV/bin/python" - 2>/dev/null <<'PY'
import sys
from importlib.metadata import version
want = {"asammdf": "8.8.28", "cantools": "45.1.0", "python-can": "4.6.1"}
sys.exit(any(version(p) != v for p, v in want.items()))
PY
}

if ! have_venv; then
    command -v python3 >/dev/null || { echo "FAIL: logs interop: python3 not found" >&2; exit 1; }
    mkdir -p "$(dirname "$VENV")"
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== logs interop: creating $VENV with ${PINS[*]}"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check "${PINS[@]}" numpy; then
            rm -rf "$VENV"
            if [[ "${LOGS_INTEROP_REQUIRED:-0}" == 1 ]]; then
                echo "FAIL: logs interop: pip could not install ${PINS[*]}" >&2
                exit 1
            fi
            echo "SKIPPED: logs interop: pip could not install ${PINS[*]} (PyPI unreachable?)"
            exit 0
        fi
    fi
    flock -u 9
fi

if [[ "${1:-}" == "--write-fixtures" ]]; then
    exec "$VENV/bin/python" scripts/logs_interop.py "$@"
fi

cargo build --quiet --locked -p wheeldiag --bin wheeldiag
WORK="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-logs-interop.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
timeout 300 "$VENV/bin/python" scripts/logs_interop.py \
    --wheeldiag "$CARGO_TARGET_DIR/debug/wheeldiag" --work "$WORK/run" "$@"
