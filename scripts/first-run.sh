#!/usr/bin/env bash
# Times the README's two commands as a new user meets them: a fresh clone of this repository,
# an empty target folder and (unless --warm-registry) an empty CARGO_HOME, so that the crates are
# downloaded too. Prints the wall time of each command; the README states the last figures.
#   scripts/first-run.sh [--warm-registry] [WORKDIR]
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
fresh_home=1
if [ "${1:-}" = "--warm-registry" ]; then fresh_home=0; shift; fi
work="${1:-$(mktemp -d /var/tmp/wheeldiag-first-run.XXXXXX)}"
mkdir -p "$work"
rm -rf "$work/clone" "$work/target" "$work/cargo-home"
git clone -q "$src" "$work/clone"
export CARGO_TARGET_DIR="$work/target"
if [ "$fresh_home" = 1 ]; then export CARGO_HOME="$work/cargo-home"; fi
unset RUSTFLAGS CARGO_BUILD_JOBS
cd "$work/clone"
main_cmd="cargo run --release -- paper --out out/paper"
test_cmd="cargo test --workspace --release"
t0=$(date +%s)
$main_cmd >"$work/main.log" 2>&1
t1=$(date +%s)
$test_cmd >"$work/test.log" 2>&1
t2=$(date +%s)
echo "commit            $(git rev-parse --short HEAD)"
echo "cores             $(nproc)"
echo "registry          $([ "$fresh_home" = 1 ] && echo "empty CARGO_HOME (crates downloaded)" || echo "warm ~/.cargo")"
echo "main command      $((t1 - t0)) s   ($main_cmd)"
echo "test command      $((t2 - t1)) s   ($test_cmd)"
echo "both              $((t2 - t0)) s"
echo "logs              $work/main.log, $work/test.log"
