#!/usr/bin/env bash
# Joins the frames of an array job into the GIF, once every task has ended:
#
#   sbatch --dependency=afterany:JOBID tools/slurm/gif.sbatch /shared/OUT/frames [icefall gif flags]
#
# afterany, not afterok: if a task failed, this job still runs and fails naming the missing frames.
# Give it the same --fps (and --dither) as the frames job.
#SBATCH --job-name=icefall-gif
#SBATCH --cpus-per-task=1
#SBATCH --output=icefall-gif-%j.log
set -euo pipefail
exec "${ICEFALL:-icefall}" gif "$@"
