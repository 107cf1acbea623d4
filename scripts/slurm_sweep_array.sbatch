#!/usr/bin/env bash
# Slurm example: the masking-ratio sweep as a job array, one training run per array task
# (`skyear sweep --index $SLURM_ARRAY_TASK_ID`; `skyear sweep --config configs/sweep.yaml --list`
# shows the grid: 34 runs, 0-33). Completed runs are skipped and interrupted ones resumed,
# so resubmitting the array (or a requeue) only does what is left. Afterwards, write the
# summary with a dependent job:
#   jid=$(MANIFEST=... sbatch --parsable scripts/slurm_sweep_array.sbatch)
#   sbatch --dependency=afterok:$jid --wrap "build/bin/skyear sweep --config configs/sweep.yaml --manifest $MANIFEST"
# See docs/distributed.md.
#SBATCH --job-name=skyear-sweep
#SBATCH --array=0-33
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=06:00:00
#SBATCH --requeue
#SBATCH --output=skyear-sweep-%A_%a.out
set -euo pipefail

SKYEAR=${SKYEAR:-build/bin/skyear}
SWEEP=${SWEEP:-configs/sweep.yaml}
MANIFEST=${MANIFEST:?set MANIFEST to the corpus manifest CSV, on a filesystem every node sees}

"$SKYEAR" --threads "${SLURM_CPUS_PER_TASK:-1}" sweep --config "$SWEEP" --manifest "$MANIFEST" \
  --index "$SLURM_ARRAY_TASK_ID"
