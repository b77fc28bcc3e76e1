#!/bin/bash
# emsopt sweep as a Slurm job array: every array task runs one shard of the sweep (which
# shard it is comes from SLURM_ARRAY_TASK_ID: `--shard auto`), then one `emsopt sweep merge`
# joins the shards. The README shows this file and .ci/slurm-sweep submits it.
#
#   sbatch --array=1-16 --export=ALL,SWEEP=big.toml deploy/slurm/sweep.sbatch
#   emsopt sweep merge big.toml shards/* --out merged     # once every task has finished
#
# Per task: one core (a point's DP runs on RAYON_NUM_THREADS threads, set from
# --cpus-per-task) and memory for one point at a time: a task peaked at 40 MB RSS running
# BL1 + OPTI1 + RT1 + DP1 on the Artemis Rural Road (1081 s), 2.5 s a point on one core
# (/usr/bin/time -v); DP1's table grows by 8 bytes per SOC node (1001 by default) and
# step, about 8 MB per 1000 s of cycle.
# A requeued task (preemption, node failure, scontrol requeue) resumes its shard: the points
# already in shards/K/results.jsonl are skipped, a torn last line is cut.
#SBATCH --job-name=emsopt-sweep
#SBATCH --array=1-4
#SBATCH --cpus-per-task=1
#SBATCH --mem=256M
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file: sbatch --export=ALL,SWEEP=big.toml ...}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
exec "${EMSOPT:-emsopt}" -q sweep "$SWEEP" --shard auto --out "${SHARDS:-shards}/${SLURM_ARRAY_TASK_ID}"
