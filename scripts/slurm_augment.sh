#!/bin/bash
# Slurm batch script for `glass augment` on MPI (issue 18); submit with `sbatch`, resubmit the
# same script after a failure or time-out: it resumes the run in OUT.
#SBATCH --job-name=glass-augment
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=16   # one rank per core; one per node: --ntasks-per-node=1 --cpus-per-task=16
#SBATCH --cpus-per-task=1      # threads per rank (exploration workers, torch's intra-op threads)
#SBATCH --time=12:00:00
set -euo pipefail
GLASS=${GLASS:-$HOME/glass/build/src/glass}
OUT=${OUT:-/shared/glass/run}      # on a filesystem rank 0's node writes; compare needs it on all
DATA=${DATA:-/shared/glass/poses}  # the landmarks (read by rank 0 only)
if [ -f "$OUT/state.json" ]; then
  ARGS=(augment --out "$OUT" --resume)
else
  ARGS=(augment --data "$DATA" --out "$OUT" --target 100000 --vertices 7000 --micro-batches 16)
fi
# Open MPI launched inside the allocation (it reads Slurm's node list); with a PMIx-enabled
# Slurm, `srun --mpi=pmix "$GLASS" …` does the same.
mpirun --bind-to core --map-by "ppr:${SLURM_NTASKS_PER_NODE}:node:PE=${SLURM_CPUS_PER_TASK}" \
  "$GLASS" "${ARGS[@]}" --threads "$SLURM_CPUS_PER_TASK" --mpi-timeout 1800
