#!/usr/bin/env bash
# FMU checks with fmpy (issue 16): see scripts/fmu_check.py (validation of the four FMUs,
# events equal to `wheeldiag diagnose` on recordings, error statuses for wrong call orders and
# bad values, two instances in one process, FMU states). Makes (once) a virtual environment
# with fmpy outside the clone, builds `wheeldiag` and the FMU library, and runs the checks;
# exits non-zero on any failure (or the checks running over 20 minutes; about 3 on an idle
# 2-core machine). Prints SKIPPED and
# exits 0 only if pip cannot install fmpy (PyPI unreachable), unless FMU_CHECK_REQUIRED=1.
# Environment: FMU_VENV (default /var/tmp/wheeldiag-fmpy-venv), CARGO_TARGET_DIR (default
# /var/tmp/wheeldiag-target).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FMU_VENV:-/var/tmp/wheeldiag-fmpy-venv}"
FMPY_VERSION="0.3.32"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac

have_venv() {
    "$VENV/bin/python" -c "import fmpy, numpy, sys; sys.exit(fmpy.__version__ != '$FMPY_VERSION')" 2>/dev/null
}

if ! have_venv; then
    command -v python3 >/dev/null || { echo "FAIL: fmu check: python3 not found" >&2; exit 1; }
    mkdir -p "$(dirname "$VENV")"
    # One creator at a time (concurrent CI jobs share the venv); a broken or stale venv is
    # rebuilt from scratch.
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== fmu check: creating $VENV with fmpy==$FMPY_VERSION"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check \
            "fmpy==$FMPY_VERSION" numpy; then
            rm -rf "$VENV"
            if [[ "${FMU_CHECK_REQUIRED:-0}" == 1 ]]; then
                echo "FAIL: fmu check: pip could not install fmpy==$FMPY_VERSION" >&2
                exit 1
            fi
            echo "SKIPPED: fmu check: pip could not install fmpy==$FMPY_VERSION (PyPI unreachable?)"
            exit 0
        fi
    fi
    flock -u 9
fi

# The debug binary, and with it the FMU library (a no-op after `cargo test --workspace`):
# `wheeldiag fmu` takes the newer of target/debug/libwheeldiag_fmu.so and its deps/ copy.
cargo build --quiet --locked -p wheeldiag --bin wheeldiag
BIN="$CARGO_TARGET_DIR/debug"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-fmu-check.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
timeout 1200 "$VENV/bin/python" scripts/fmu_check.py --wheeldiag "$BIN/wheeldiag" --work "$WORK/run" "$@"
