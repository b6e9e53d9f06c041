#!/usr/bin/env bash
# One task of a Slurm array job rendering an animation: every task simulates the whole motion and
# renders its interleaved share of the frames (--shard auto reads the task's place in the array)
# into the shared OUT folder. A task that is killed or re-queued starts again where it stopped.
#
#   sbatch --array=1-8 tools/slurm/frames.sbatch SCENE.dae --out /shared/OUT [icefall sim flags]
#
# Set ICEFALL to the icefall binary when it is not on the nodes' PATH. OUT must be on a file
# system every node sees (its parent must exist: a missing one is refused, not created).
#SBATCH --job-name=icefall-frames
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=icefall-frames-%A_%a.log
set -euo pipefail
# exec: Slurm's SIGTERM (time limit, pre-emption) reaches icefall itself, which then removes the
# frame it was writing.
threads=()
[[ -n ${SLURM_CPUS_PER_TASK:-} ]] && threads=(--threads "$SLURM_CPUS_PER_TASK")
exec "${ICEFALL:-icefall}" sim "$@" --shard auto "${threads[@]}" -q
