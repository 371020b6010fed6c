#!/bin/bash
# A sweep in chunks through GNU parallel (Debian package `parallel`): JOBS processes at a time
# on this machine (add --sshlogin to spread them over several that share the folder). The job
# log records every chunk that finished, so running the script again after a crash, a Ctrl-C
# or a failed chunk runs only the chunks that did not finish (--resume-failed); inside a chunk,
# raymarch skips the frames that are already complete. Then the folder is stitched.
#
#   bash examples/cluster/parallel.sh                  # 8 chunks, 2 at a time, into ./sweep
#   CHUNKS=16 JOBS=4 GPUS=4 OUT=/data/sweep bash examples/cluster/parallel.sh   # one GPU per slot
#   bash examples/cluster/parallel.sh --surface schwarz --param c --from -1 --to 1 --frames 200
#
# Arguments, if any, replace the animation's options below; STITCH names the joined file
# (default OUT.mp4, which needs imageio-ffmpeg; OUT.gif, OUT.webp or OUT.png for APNG work without).
set -euo pipefail

CHUNKS=${CHUNKS:-8}
JOBS=${JOBS:-2}
OUT=${OUT:-sweep}
STITCH=${STITCH:-$OUT.mp4}
# The animation: any `raymarch animate` options, the same for every chunk.
if [[ $# -eq 0 ]]; then set -- --frames 400 --size 960x540 --ssaa 2; fi
ANIMATE=(raymarch animate "$@" -o "$OUT" -q)
# With GPUS set, job slot k (1..JOBS) renders on EGL device k-1: one process per GPU.
DEVICE=()
if [[ -n "${GPUS:-}" ]]; then
  DEVICE=(--egl-device '{= $_ = (slot() - 1) % '"$GPUS"' =}')
fi

parallel -q --jobs "$JOBS" --joblog "$OUT.joblog" --resume-failed --halt soon,fail=1 \
  "${ANIMATE[@]}" "${DEVICE[@]}" --chunk-index {} --chunk-count "$CHUNKS" ::: $(seq 0 $((CHUNKS - 1)))
raymarch animate --stitch "$OUT" -o "$STITCH"
