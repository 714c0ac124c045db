#!/bin/sh
# Copies the repository's own input files into fuzz/corpus/<target>/ as seed corpora (the
# corpora are gitignored; libFuzzer adds what it finds there). Run from anywhere:
#   fuzz/seed-corpora.sh
# then e.g. RUSTC_BOOTSTRAP=1 cargo fuzz run scenario_file -- -runs=10000000
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
corpus="$here/corpus"

seed() { # seed TARGET FILE [NAME]: copy FILE into corpus/TARGET/ (named after its path)
    mkdir -p "$corpus/$1"
    name=${3:-$(printf '%s' "${2#"$root"/}" | tr '/' '_')}
    cp "$2" "$corpus/$1/$name"
}

# Scenario files: every scenario of the repository.
for f in $(find "$root/scenarios" -name '*.toml' | sort); do seed scenario_file "$f"; done
# Campaign files.
for f in "$root"/campaigns/*.toml; do seed campaign_file "$f"; done
# meta.toml: the recordings of the foreign-plant fixtures and the hand-written seeds of
# fuzz/seeds/meta_toml/ ([channels], [can], [inverter], [rates], [diagnosis], motor-bench).
for f in $(find "$root/crates/session/tests/fixtures" -name meta.toml | sort) \
    "$here"/seeds/meta_toml/*.toml; do
    seed meta_toml "$f"
done

# Log readers. MDF4: the asammdf fixtures (one and several channel groups).
for f in "$root"/crates/logs/tests/fixtures/*.mf4; do
    seed mf4_reader "$f"
    seed mf4_channels "$f"
done
# CSV: the first 40 rows of the recorded motor logs (small seeds run faster).
for f in $(find "$root/crates/session/tests/fixtures" -name '*.csv' | sort); do
    mkdir -p "$corpus/csv_reader"
    head -n 40 "$f" >"$corpus/csv_reader/$(printf '%s' "${f#"$root"/}" | tr '/' '_')"
done
# ASC (first byte even) and candump (first byte odd) text.
mkdir -p "$corpus/can_text_reader"
printf '\000date Thu Dec 17 01:00:00.000 am 2026\nbase hex  timestamps absolute\n   0.001000 1  123             Rx   d 8 01 02 03 04 05 06 07 08\n   0.002000 2  1ABCDEFx        Rx   d 2 FF 00\n' \
    >"$corpus/can_text_reader/asc"
printf '\001(0.001000) can0 123#0102030405060708\n(0.002000) can1 1ABCDEF0#FF00\n(0.003000) can0 321##1112233\n' \
    >"$corpus/can_text_reader/candump"
# DBC text for can_source (its other half, the BLF, starts from the empty input).
seed can_source "$root/crates/logs/src/can/robustness_seed.dbc"
# Inputs that crashed once (fixed since): regressions/TARGET/.
for d in "$here"/regressions/*/; do
    [ -d "$d" ] || continue
    for f in "$d"*; do seed "$(basename "$d")" "$f"; done
done
ls "$corpus" | while read -r t; do echo "$t: $(ls "$corpus/$t" | wc -l) seeds"; done
