#!/bin/bash
# One slice of a campaign per task of a Slurm array job (docs/campaigns.md, "Slurm").
# `wheeldiag campaign` is run without --shard: it takes K/N from SLURM_ARRAY_TASK_ID,
# SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT (K = id - min + 1), so any --array=A-B works
# (not one with a :step). Task K writes SLICES/shard-ID.
#
#   jid=$(sbatch --parsable --array=1-16 campaign-array.sbatch campaigns/broad.toml slices/broad)
#   sbatch --dependency=afterok:$jid campaign-merge.sbatch slices/broad out/broad
#
# Arguments: CAMPAIGN.toml SLICES (relative paths are from the submit folder). Environment:
# WHEELDIAG, the binary (default: `wheeldiag` on PATH). Each task runs --jobs
# $SLURM_CPUS_PER_TASK (1 unless --cpus-per-task is given). Options given to sbatch on the
# command line override the #SBATCH lines below.
#SBATCH --job-name=wheeldiag-slices
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: sbatch --array=1-N campaign-array.sbatch CAMPAIGN.toml SLICES" >&2
    exit 2
fi
if [[ -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    echo "campaign-array.sbatch: SLURM_ARRAY_TASK_ID is not set: submit with sbatch --array=1-N" >&2
    exit 2
fi
mkdir -p "$2"
exec "${WHEELDIAG:-wheeldiag}" -q campaign "$1" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$2/shard-$SLURM_ARRAY_TASK_ID"
