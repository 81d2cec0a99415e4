#!/bin/bash
# Slurm: joins the shards sweep.sbatch wrote into one table (table.md, table.csv) and the
# sweep's figures, in OUT/merged. Submit it after the array: --dependency=afterok:<job id>.
#SBATCH --job-name=tracksim-merge
#SBATCH --time=00:05:00
set -euo pipefail
OUT="${OUT:-$SLURM_SUBMIT_DIR/sweep-circle}"
tracksim sweep merge "$OUT"/shard-* --out "$OUT/merged"
