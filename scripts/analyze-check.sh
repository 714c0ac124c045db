#!/usr/bin/env bash
# `wheeldiag analyze` against faultdiagnosistoolbox 0.12.5 (issue 14): see
# scripts/analyze/fdt_check.py for the checks (detectability and isolability of the model, of
# each scope and of the implemented residuals with and without the proposed tests; MSO counts).
# Makes (once) a virtual environment outside the clone with the pinned packages of
# scripts/analyze/requirements.txt, builds `wheeldiag`, exports the analysis as JSON and runs
# the checks; exits non-zero on any mismatch (or a check running over 5 minutes). Prints
# SKIPPED and exits 0 only if pip cannot install the packages (PyPI unreachable), unless
# ANALYZE_CHECK_REQUIRED=1. Environment: ANALYZE_VENV (default /var/tmp/wheeldiag-fdt-venv),
# CARGO_TARGET_DIR (default /var/tmp/wheeldiag-target).
#
#   scripts/analyze-check.sh                 # the checks
#   scripts/analyze-check.sh --mso-max 1000  # without the vehicle scope's 298 469 MSO sets
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${ANALYZE_VENV:-/var/tmp/wheeldiag-fdt-venv}"
REQ="scripts/analyze/requirements.txt"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac

# The venv matches when every pinned package has its pinned version.
have_venv() {
    "$VENV/bin/python" - "$REQ" 2>/dev/null <<'PY'
import sys
from importlib.metadata import version
pins = [l.split("==") for l in open(sys.argv[1]) if "==" in l and not l.startswith("#")]
sys.exit(any(version(p.strip()) != v.strip() for p, v in pins))
PY
}

if ! have_venv; then
    command -v python3 >/dev/null || { echo "FAIL: analyze check: python3 not found" >&2; exit 1; }
    mkdir -p "$(dirname "$VENV")"
    # One creator at a time (concurrent CI jobs share the venv); a stale venv is rebuilt.
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== analyze check: creating $VENV with faultdiagnosistoolbox==0.12.5 ($REQ)"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$REQ"; then
            rm -rf "$VENV"
            if [[ "${ANALYZE_CHECK_REQUIRED:-0}" == 1 ]]; then
                echo "FAIL: analyze check: pip could not install $REQ" >&2
                exit 1
            fi
            echo "SKIPPED: analyze check: pip could not install $REQ (PyPI unreachable?)"
            exit 0
        fi
    fi
    flock -u 9
fi

# The debug binary (a no-op after `cargo test --workspace`).
cargo build --quiet --locked -p wheeldiag --bin wheeldiag
WORK="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-analyze-check.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
"$CARGO_TARGET_DIR/debug/wheeldiag" analyze --format json > "$WORK/analysis.json"
timeout 300 "$VENV/bin/python" scripts/analyze/fdt_check.py "$WORK/analysis.json" "$@"
