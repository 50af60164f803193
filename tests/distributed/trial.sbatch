#!/bin/bash
#SBATCH --job-name=radnav-trial
#SBATCH --array=0-49
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --requeue
# One shard per array task (TRIAL_SHARDS, 50 by default, matches --array=0-49); a
# preempted or requeued task resumes from its checkpoint. Submit from the directory that
# holds this file and shard-task.sh: Slurm runs a copy of this script, so shard-task.sh is
# found through the submit directory, which is also where ckpt/ and parts/ go.
set -euo pipefail
export TRIAL_THREADS="${SLURM_CPUS_PER_TASK:?no --cpus-per-task}"
exec bash "$SLURM_SUBMIT_DIR/shard-task.sh" "${SLURM_ARRAY_TASK_ID:?submit as a job array (--array)}"
