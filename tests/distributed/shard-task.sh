#!/usr/bin/env bash
# One shard of the statistical trial (docs/TRIALS.md), for any batch engine.
#
#   bash shard-task.sh [I]
#
# I is the shard index: the first argument, else $HQ_TASK_ID (a HyperQueue task array),
# else $SLURM_ARRAY_TASK_ID (a Slurm job array). The trial is set by the environment:
#   TRIAL_PRESET   (paper-2mps)   TRIAL_DESCENTS (200000)   TRIAL_SEED (1)
#   TRIAL_SHARDS   (50)           TRIAL_THREADS  (0: all cores)
# The checkpoint and the part go to ckpt/part-I.ckpt and parts/part-I.json under the
# working directory, so a task that is killed and started again with the same I resumes
# from its checkpoint. `radnav` comes from PATH and replaces this shell (exec), so the
# engine's task process is radnav itself and a signal sent to the task reaches it.
set -euo pipefail

i="${1:-${HQ_TASK_ID:-${SLURM_ARRAY_TASK_ID:-}}}"
if [ -z "$i" ]; then
  echo "shard-task.sh: no shard index (give it as the argument, or run as a HyperQueue or Slurm array task)" >&2
  exit 2
fi
if ! [[ "$i" =~ ^[0-9]+$ ]]; then
  echo "shard-task.sh: shard index '$i' is not a non-negative integer" >&2
  exit 2
fi
preset="${TRIAL_PRESET:-paper-2mps}"
descents="${TRIAL_DESCENTS:-200000}"
seed="${TRIAL_SEED:-1}"
shards="${TRIAL_SHARDS:-50}"
threads="${TRIAL_THREADS:-0}"

mkdir -p ckpt parts
exec radnav lander montecarlo --preset "$preset" --descents "$descents" --seed "$seed" \
  --threads "$threads" \
  --shard "$i/$shards" \
  --checkpoint "ckpt/part-$i.ckpt" \
  --out "parts/part-$i.json"
