#!/bin/bash
# The follow-up of sweep.sbatch: once every array task has finished without error, one
# `emsopt sweep merge` joins the shards into MERGED (results.csv, results.jsonl,
# sweep_summary.json, figures). Submitted with a dependency on the array, it starts only
# when all its tasks have completed with exit code 0 (`afterok` on an array waits for every
# task; a requeued task is waited for again); deploy/slurm/submit.sh submits both:
#
#   array=$(sbatch --parsable --array=1-16 --export=ALL,SWEEP=big.toml deploy/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$array --export=ALL,SWEEP=big.toml deploy/slurm/merge.sbatch
#
# `emsopt sweep merge` exits non-zero when points are missing or duplicated, so the job fails
# (after listing them) rather than publish a partial sweep as whole. Memory: the merge
# streams the records and holds about 0.9 kB per point (100 000 points of two strategies
# peaked at 147 MB): submit.sh passes --mem from `emsopt sweep SWEEP --plan`
# (merge_memory_mb); the 1 GB below is enough for some 700 000 points.
#SBATCH --job-name=emsopt-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --open-mode=append
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file: sbatch --export=ALL,SWEEP=big.toml ...}"
shards="${SHARDS:-shards}"
exec "${EMSOPT:-emsopt}" -q sweep merge "$SWEEP" "$shards"/* --out "${MERGED:-merged}"
