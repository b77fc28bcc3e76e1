#!/bin/bash
# emsopt sweep as a Slurm job array: every array task runs one shard of the sweep (which
# shard it is comes from SLURM_ARRAY_TASK_ID: `--shard auto`), then merge.sbatch joins the
# shards. The README shows this file and .ci/slurm-sweep submits it with submit.sh.
#
#   deploy/slurm/submit.sh big.toml 16     # this array, sized by --plan, and its merge job
#   sbatch --array=1-16 --mem=160M --export=ALL,SWEEP=big.toml deploy/slurm/sweep.sbatch
#
# Per task: one core (a point's DP runs on RAYON_NUM_THREADS threads, set from
# --cpus-per-task) and memory for one point at a time, the largest peak of the sweep's
# strategies: `emsopt sweep big.toml --plan` gives it from the measured peaks (BL, OPTI and
# RT 9-10 MB, DP2 23 MB, DP1 over the polarisation 91 MB on the 1081 s Artemis Rural Road,
# DP's growing with the cycle; README, Sweeps) with half again for headroom; submit.sh
# passes it as --mem, which overrides the default below (BL1 + OPTI1 + RT1 + DP1: 160 MB).
# A requeued task (preemption, node failure, scontrol requeue) resumes its shard: the points
# already in shards/K/results.jsonl are skipped, a torn last line is cut.
#SBATCH --job-name=emsopt-sweep
#SBATCH --array=1-4
#SBATCH --cpus-per-task=1
#SBATCH --mem=160M
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file: sbatch --export=ALL,SWEEP=big.toml ...}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
exec "${EMSOPT:-emsopt}" -q sweep "$SWEEP" --shard auto --out "${SHARDS:-shards}/${SLURM_ARRAY_TASK_ID}"
