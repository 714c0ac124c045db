#!/usr/bin/env bash
# The Python package (issue 15): installs it the way the README says (`python -m pip install .`
# from the repository root) into a fresh virtual environment and imports it, then into the
# test environment, and runs its pytest suite (python/tests/: simulate against the CLI on the
# paper scenarios, diagnose of arrays against folders, the streaming Diagnoser against the
# batch diagnosis sample for sample, bad input, the examples of examples/python/).
#
# The test environment (pinned: python/requirements-test.txt, the foreign-plant harness's set
# plus pandas) is made once outside the clone, under a lock, and rebuilt when the requirements
# change. Prints SKIPPED and exits 0 only if pip cannot install them (PyPI unreachable), unless
# PYTHON_CHECK_REQUIRED=1. Exits non-zero on any failure, on a run of no test (pytest's exit
# code 5), or on a check running over 15 minutes.
#
# Builds: pip builds the extension with maturin into CARGO_TARGET_DIR (default
# /var/tmp/wheeldiag-target). In CI (CI=true, or PYTHON_CHECK_PROFILE=dev) it builds with
# cargo's dev profile, whose dependencies `cargo test --workspace` has just built; the wheel a
# user's `pip install .` builds is a release build (BENCHMARKS.md measures that one).
# Environment: PYTHON_CHECK_VENV (default /var/tmp/wheeldiag-python-venv), CARGO_TARGET_DIR,
# PYTHON_CHECK_PROFILE (release or dev), WHEELDIAG_BIN (the CLI the results are compared with;
# default: the debug build, built here if missing).
#
#   scripts/python-check.sh [PYTEST ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
REPO="$PWD"
VENV="${PYTHON_CHECK_VENV:-/var/tmp/wheeldiag-python-venv}"
REQ="python/requirements-test.txt"
FOREIGN_REQ="scripts/foreign/requirements.txt"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac
PROFILE="${PYTHON_CHECK_PROFILE:-$([[ "${CI:-}" == true ]] && echo dev || echo release)}"

skip_or_fail() {
    if [[ "${PYTHON_CHECK_REQUIRED:-0}" == 1 ]]; then
        echo "FAIL: python check: $1" >&2
        exit 1
    fi
    echo "SKIPPED: python check: $1 (PyPI unreachable?)"
    exit 0
}

# The venv is current if it was made from exactly these requirements.
stamp() { cat "$REQ" "$FOREIGN_REQ"; }
have_venv() {
    [[ -x "$VENV/bin/python" ]] && cmp -s <(stamp) "$VENV/requirements.stamp" &&
        "$VENV/bin/python" -c "import numpy, pandas, pytest, gym_electric_motor, vehiclemodels" 2>/dev/null
}

command -v python3 >/dev/null || { echo "FAIL: python check: python3 not found" >&2; exit 1; }
if ! have_venv; then
    mkdir -p "$(dirname "$VENV")"
    # One creator at a time (concurrent CI jobs share the venv); a broken or stale venv is
    # rebuilt from scratch.
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== python check: creating $VENV from $REQ"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$REQ"; then
            rm -rf "$VENV"
            skip_or_fail "pip could not install $REQ"
        fi
        stamp >"$VENV/requirements.stamp"
    fi
    flock -u 9
fi

WORK="$(mktemp -d "${TMPDIR:-/tmp}/wheeldiag-python-check.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

# maturin's PEP 517 backend takes cargo's profile from here (release otherwise).
if [[ "$PROFILE" == dev ]]; then
    export MATURIN_PEP517_ARGS="--profile dev"
fi
# One build at a time in the shared target folder (pip's own build folder is temporary).
install() {
    local python="$1"
    (cd "$REPO" && flock "$CARGO_TARGET_DIR/.python-check.lock" \
        "$python" -m pip install --quiet --disable-pip-version-check .)
}
mkdir -p "$CARGO_TARGET_DIR"

echo "== python check: python -m pip install . into a fresh venv ($PROFILE build)"
python3 -m venv "$WORK/fresh"
if ! install "$WORK/fresh/bin/python" 2>"$WORK/pip.err"; then
    if grep -qiE "connection|resolve|network|could not find a version" "$WORK/pip.err"; then
        cat "$WORK/pip.err" >&2
        skip_or_fail "pip could not fetch the build requirements"
    fi
    cat "$WORK/pip.err" >&2
    echo "FAIL: python check: python -m pip install . failed" >&2
    exit 1
fi
(cd "$WORK" && "$WORK/fresh/bin/python" -c '
import wheeldiag, numpy
d = wheeldiag.Diagnoser.bench(motor="lab-pmsm")
assert d.step_motor("bench", 0.0, 0, 0, 0, 0, 0, 0) == []
assert "e-class-sedan" in wheeldiag.presets()["vehicle"]
print("wheeldiag", wheeldiag.__version__, "imports in a fresh venv")
')

echo "== python check: the same into the test venv (${SECONDS} s so far)"
"$VENV/bin/pip" uninstall --quiet --yes wheeldiag >/dev/null 2>&1 || true
install "$VENV/bin/python"

if [[ -z "${WHEELDIAG_BIN:-}" ]]; then
    cargo build --quiet --locked -p wheeldiag --bin wheeldiag
    export WHEELDIAG_BIN="$CARGO_TARGET_DIR/debug/wheeldiag"
fi

echo "== python check: pytest python/tests (${SECONDS} s so far)"
export MPLBACKEND=Agg MPLCONFIGDIR="$VENV/mplconfig" PYTHONDONTWRITEBYTECODE=1
set +e
(cd "$WORK" && timeout 900 "$VENV/bin/python" -m pytest -p no:cacheprovider -q \
    "$REPO/python/tests" "$@")
rc=$?
set -e
if [[ $rc == 5 ]]; then
    echo "FAIL: python check: pytest collected no test" >&2
    exit 1
fi
echo "== python check: done in ${SECONDS} s (exit $rc)"
exit $rc
