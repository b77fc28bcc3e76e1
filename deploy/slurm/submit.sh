#!/bin/bash
# deploy/slurm/submit.sh SWEEP TASKS [SBATCH_OPTION ...]: a sweep on Slurm in one command:
# the job array of deploy/slurm/sweep.sbatch (TASKS one-core tasks, each one shard), each
# task asking for the memory `emsopt sweep SWEEP --plan` gives (the measured peak of the
# sweep's largest strategy on its longest cycle, with headroom: README, Sweeps), and the
# merge job deploy/slurm/merge.sbatch with the merge memory --plan gives, which starts when
# every task has completed without error (--dependency=afterok on the array). The other options go to both sbatch calls
# (--partition, --account, --time). EMSOPT, SHARDS and MERGED are passed on (defaults:
# emsopt on PATH, shards/, merged/). Prints the two job ids.
#
#   deploy/slurm/submit.sh big.toml 64 --partition=short
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: deploy/slurm/submit.sh SWEEP TASKS [SBATCH_OPTION ...]" >&2
  exit 2
fi
sweep="$1"
tasks="$2"
shift 2
case "$tasks" in
  '' | *[!0-9]* | 0) echo "submit.sh: TASKS='$tasks': give the number of array tasks, 1 or more" >&2; exit 2 ;;
esac
here="$(cd "$(dirname "$0")" && pwd)"
plan="$("${EMSOPT:-emsopt}" -q sweep "$sweep" --plan)"
mem="$(printf '%s\n' "$plan" | sed -n 's/^ *"task_memory_mb": *\([0-9]*\).*/\1/p')"
points="$(printf '%s\n' "$plan" | sed -n 's/^ *"points": *\([0-9]*\).*/\1/p')"
merge_mem="$(printf '%s\n' "$plan" | sed -n 's/^ *"merge_memory_mb": *\([0-9]*\).*/\1/p')"
[ -n "$mem" ] && [ -n "$points" ] && [ -n "$merge_mem" ] || { echo "submit.sh: emsopt sweep --plan gave no memory figure: $plan" >&2; exit 1; }
if [ "$tasks" -gt "$points" ]; then
  echo "submit.sh: $tasks tasks for $points points: give at most $points (a task with no point does nothing)" >&2
  exit 2
fi
array="$(sbatch --parsable --array="1-$tasks" --mem="${mem}M" --export=ALL,SWEEP="$sweep" "$@" "$here/sweep.sbatch")"
array="${array%%;*}"
merge="$(sbatch --parsable --dependency="afterok:$array" --mem="${merge_mem}M" --export=ALL,SWEEP="$sweep" "$@" "$here/merge.sbatch")"
merge="${merge%%;*}"
echo "array $array: $tasks tasks of ${mem} MB for $points points"
echo "merge $merge: ${merge_mem} MB, after every task of $array completes"
