#!/bin/bash
# Merges the slices of scripts/slurm/campaign-array.sbatch into the campaign's output (the
# files an unsharded run writes), after the array job:
#
#   sbatch --dependency=afterok:$jid campaign-merge.sbatch slices/broad out/broad
#
# Arguments: SLICES OUT (relative paths are from the submit folder). Checks first that
# SLICES holds the slices shard-* of one array, every one of 1/N .. N/N once (shard.txt), so a
# folder left over from an earlier array of another size is refused, not merged. Environment:
# WHEELDIAG, the binary (default: `wheeldiag` on PATH).
#SBATCH --job-name=wheeldiag-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=slurm-%j.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: sbatch --dependency=afterok:JOBID campaign-merge.sbatch SLICES OUT" >&2
    exit 2
fi
slices=("$1"/shard-*)
if [[ ! -d "${slices[0]}" ]]; then
    echo "campaign-merge.sbatch: no slice folders $1/shard-*" >&2
    exit 1
fi
# Each slice's shard.txt is K/N; all N equal, every K from 1 to N present once.
declare -A seen=()
n=""
for s in "${slices[@]}"; do
    if [[ ! -f "$s/shard.txt" ]]; then
        echo "campaign-merge.sbatch: $s/shard.txt is missing (not a finished slice)" >&2
        exit 1
    fi
    kn="$(tr -d '[:space:]' < "$s/shard.txt")"
    k="${kn%/*}"
    if [[ -n "$n" && "${kn#*/}" != "$n" ]]; then
        echo "campaign-merge.sbatch: $s is slice $kn, others are of $n (folders of two arrays in $1?)" >&2
        exit 1
    fi
    n="${kn#*/}"
    if [[ -n "${seen[$k]:-}" ]]; then
        echo "campaign-merge.sbatch: slice $kn twice: ${seen[$k]} and $s" >&2
        exit 1
    fi
    seen[$k]="$s"
done
if [[ "${#seen[@]}" -ne "$n" ]]; then
    echo "campaign-merge.sbatch: ${#seen[@]} of $n slices in $1" >&2
    exit 1
fi
exec "${WHEELDIAG:-wheeldiag}" -q campaign merge "${slices[@]}" --out "$2"
