#!/bin/bash
# A long sweep as a Slurm job array: every array task renders one contiguous chunk of the frames
# into a shared folder, then one last job, which waits for the whole array, stitches the folder.
#
#   bash examples/cluster/slurm.sh                 # on the login node: submits both jobs
#   CHUNKS=100 OUT=/scratch/$USER/sweep bash examples/cluster/slurm.sh submit --frames 8000 --size 3840x2160
#
# Arguments after the step (submit, chunk, stitch) replace the animation's options below.
#
# raymarch animate reads its chunk from Slurm itself: chunk (SLURM_ARRAY_TASK_ID -
# SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP of SLURM_ARRAY_TASK_COUNT. Every task must run
# the same command (same --frames, scene, camera, size, --ssaa, tracing); a task that is run
# again (requeued, or the whole script resubmitted) skips the frames that are already complete.
#SBATCH --job-name=raymarch-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=raymarch-%A_%a.log
set -euo pipefail

CHUNKS=${CHUNKS:-40}
OUT=${OUT:-$PWD/sweep}
STITCH=${STITCH:-$OUT.mp4}
STEP=${1:-submit}
shift || true
# The animation: any `raymarch animate` options, the same for every chunk.
if [[ $# -eq 0 ]]; then set -- --frames 4000 --size 1920x1080 --ssaa 2; fi
ANIMATE=(raymarch animate "$@" -o "$OUT" -q)

case "$STEP" in
  submit)
    array=$(sbatch --parsable --array=0-$((CHUNKS - 1)) --gres=gpu:1 --export=ALL,OUT="$OUT" "$0" chunk "$@")
    sbatch --dependency=afterok:"${array%%;*}" --export=ALL,OUT="$OUT",STITCH="$STITCH" "$0" stitch
    ;;
  chunk)
    # EGL picks the task's GPU by itself where Slurm hides the others (ConstrainDevices); where
    # a node shows all of its GPUs to every task, add --egl-device N (EGL's own device order,
    # which need not be CUDA's).
    exec "${ANIMATE[@]}"
    ;;
  stitch)
    exec raymarch animate --stitch "$OUT" -o "$STITCH"
    ;;
  *)
    echo "usage: $0 [submit|chunk|stitch]" >&2
    exit 2
    ;;
esac
