#!/bin/bash
# Slurm: a sweep as a job array, one shard per task; then merge.sbatch joins the shards.
#   jid=$(sbatch --parsable sweep.sbatch)
#   sbatch --dependency=afterok:$jid merge.sbatch
# Each task runs the points whose ids hash to its index (SLURM_ARRAY_TASK_ID), into its
# own directory under OUT; the four tasks together are the whole grid.
#SBATCH --job-name=tracksim-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
set -euo pipefail
GRID="circle --vref 0.1:0.8:0.1 --to 0.1,0.05 --plant kinematic,physics"
OUT="${OUT:-$SLURM_SUBMIT_DIR/sweep-circle}"
tracksim sweep $GRID --shards 4 --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
