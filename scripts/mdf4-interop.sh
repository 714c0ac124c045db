#!/usr/bin/env bash
# MDF4 interoperability with asammdf (issue 6): see scripts/mdf4_interop.py for the checks.
# Makes (once) a virtual environment with asammdf outside the clone, builds `wheeldiag` and the
# `log_dump` example, and runs the checks; exits non-zero on any mismatch (or a check running
# over 5 minutes). Prints SKIPPED and exits 0 only if pip cannot install asammdf (PyPI
# unreachable), unless MDF4_INTEROP_REQUIRED=1 (then that fails too). Environment: MDF4_VENV
# (default /var/tmp/wheeldiag-mdf4-venv), CARGO_TARGET_DIR (default /var/tmp/wheeldiag-target).
#
#   scripts/mdf4-interop.sh                      # the checks
#   scripts/mdf4-interop.sh --write-fixtures DIR # regenerate the asammdf test fixtures
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${MDF4_VENV:-/var/tmp/wheeldiag-mdf4-venv}"
ASAMMDF_VERSION="8.8.28"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
# A relative target folder is relative to the clone.
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac

have_venv() {
    "$VENV/bin/python" -c "import asammdf, numpy, sys; sys.exit(asammdf.__version__ != '$ASAMMDF_VERSION')" 2>/dev/null
}

if ! have_venv; then
    command -v python3 >/dev/null || { echo "FAIL: mdf4 interop: python3 not found" >&2; exit 1; }
    mkdir -p "$(dirname "$VENV")"
    # One creator at a time (concurrent CI jobs share the venv); a broken or stale venv is
    # rebuilt from scratch.
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== mdf4 interop: creating $VENV with asammdf==$ASAMMDF_VERSION"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check \
            "asammdf==$ASAMMDF_VERSION" numpy; then
            rm -rf "$VENV"
            if [[ "${MDF4_INTEROP_REQUIRED:-0}" == 1 ]]; then
                echo "FAIL: mdf4 interop: pip could not install asammdf==$ASAMMDF_VERSION" >&2
                exit 1
            fi
            echo "SKIPPED: mdf4 interop: pip could not install asammdf==$ASAMMDF_VERSION (PyPI unreachable?)"
            exit 0
        fi
    fi
    flock -u 9
fi

if [[ "${1:-}" == "--write-fixtures" ]]; then
    exec "$VENV/bin/python" scripts/mdf4_interop.py "$@"
fi

# The debug binaries (no-ops after `cargo test --workspace`, which builds both).
cargo build --quiet --locked -p wheeldiag --bin wheeldiag
cargo build --quiet --locked -p wheeldiag-logs --example log_dump
BIN="$CARGO_TARGET_DIR/debug"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-mdf4-interop.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
# A hung check is a failure, not a stuck CI job.
timeout 300 "$VENV/bin/python" scripts/mdf4_interop.py \
    --wheeldiag "$BIN/wheeldiag" --log-dump "$BIN/examples/log_dump" --work "$WORK/run" "$@"
