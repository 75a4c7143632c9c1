#!/usr/bin/env bash
#SBATCH --job-name=rendeq-part
# One task of a Slurm job array: task i of PARTS renders sample indices
# [i*SPP/PARTS, (i+1)*SPP/PARTS) of SCENE into OUT/part-i.state (and its
# EXR/PNG preview), checkpointing as it goes. A task that is requeued or
# restarted after a kill resumes from its checkpoint instead of starting over.
# Submitted by submit.sh; see docs/guide/distributed-rendering.md.
#
# Environment: SCENE, SPP, PARTS, OUT; optional RENDEQ (the binary, default
# `rendeq`), CHECKPOINT_EVERY (default 60s), RENDER_FLAGS (more render flags,
# e.g. "--resolution 1920x1080 --layers"; the same for every part).
set -euo pipefail
: "${SCENE:?} ${SPP:?} ${PARTS:?} ${OUT:?}"
i=${SLURM_ARRAY_TASK_ID:?submit this script as a job array (sbatch --array=0-N)}
start=$(( i * SPP / PARTS ))
end=$(( (i + 1) * SPP / PARTS ))
state="$OUT/part-$i.state"
resume=()
if [[ -f "$state" ]]; then
    resume=(--resume "$state")
fi
# shellcheck disable=SC2086 # RENDER_FLAGS is a list of flags
exec "${RENDEQ:-rendeq}" render "$SCENE" --samples "$start..$end" \
    -o "$OUT/part-$i.exr" --checkpoint "$state" \
    --checkpoint-every "${CHECKPOINT_EVERY:-60s}" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" "${resume[@]}" ${RENDER_FLAGS:-}
