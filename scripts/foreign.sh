#!/usr/bin/env bash
# Foreign-plant harness (issue 12): drive recordings from gym-electric-motor 3.0.3 and motulator
# 0.5.0, vehicle recordings from commonroad-vehicle-models 3.0.2, replayed by `wheeldiag
# diagnose` and scored (scripts/foreign/README.md). Makes (once, under a lock) a virtual
# environment with the pinned packages of scripts/foreign/requirements.txt outside the clone.
# Prints SKIPPED and exits 0 only if pip cannot install them (PyPI unreachable), unless
# FOREIGN_REQUIRED=1. Exits non-zero on a harness failure; with --check also when a criterion
# of issue 12 fails. Environment: FOREIGN_VENV (default /var/tmp/wheeldiag-foreign-venv),
# CARGO_TARGET_DIR (default /var/tmp/wheeldiag-target).
#
#   scripts/foreign.sh [--short|--full] [--check] [--wheeldiag PATH] [--out DIR]
#   scripts/foreign.sh --write-fixtures DIR [--wheeldiag PATH]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FOREIGN_VENV:-/var/tmp/wheeldiag-foreign-venv}"
REQ="scripts/foreign/requirements.txt"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/var/tmp/wheeldiag-target}"
case "$CARGO_TARGET_DIR" in /*) ;; *) CARGO_TARGET_DIR="$PWD/$CARGO_TARGET_DIR" ;; esac

WHEELDIAG=""
OUT="out/foreign"
ARGS=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --wheeldiag) WHEELDIAG="$2"; shift 2 ;;
        --out) OUT="$2"; shift 2 ;;
        *) ARGS+=("$1"); shift ;;
    esac
done

# The venv is current if it holds exactly the pinned set (its stamp is the requirements file).
have_venv() {
    [[ -x "$VENV/bin/python" ]] && cmp -s "$REQ" "$VENV/requirements.stamp" &&
        "$VENV/bin/python" -c "import gym_electric_motor, gem_controllers, motulator, vehiclemodels" 2>/dev/null
}

if ! have_venv; then
    command -v python3 >/dev/null || { echo "FAIL: foreign plants: python3 not found" >&2; exit 1; }
    mkdir -p "$(dirname "$VENV")"
    # One creator at a time (concurrent CI jobs share the venv); a broken or stale venv is
    # rebuilt from scratch.
    exec 9>"$VENV.lock"
    flock 9
    if ! have_venv; then
        echo "== foreign plants: creating $VENV from $REQ"
        python3 -m venv --clear "$VENV"
        if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$REQ"; then
            rm -rf "$VENV"
            if [[ "${FOREIGN_REQUIRED:-0}" == 1 ]]; then
                echo "FAIL: foreign plants: pip could not install $REQ" >&2
                exit 1
            fi
            echo "SKIPPED: foreign plants: pip could not install $REQ (PyPI unreachable?)"
            exit 0
        fi
        cp "$REQ" "$VENV/requirements.stamp"
    fi
    flock -u 9
fi

if [[ -z "$WHEELDIAG" ]]; then
    cargo build --quiet --locked --release -p wheeldiag --bin wheeldiag
    WHEELDIAG="$CARGO_TARGET_DIR/release/wheeldiag"
fi
# Matplotlib (pulled in by gem) must not look for a display; its cache stays in the venv.
export MPLBACKEND=Agg MPLCONFIGDIR="$VENV/mplconfig" PYTHONDONTWRITEBYTECODE=1
exec "$VENV/bin/python" scripts/foreign/harness.py --wheeldiag "$WHEELDIAG" --out "$OUT" ${ARGS[@]+"${ARGS[@]}"}
