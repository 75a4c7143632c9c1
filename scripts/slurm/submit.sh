#!/usr/bin/env bash
# Submits a render as a Slurm job array of PARTS sample ranges and a merge job
# that runs after all of them succeeded. Prints the two job ids.
#
#   scripts/slurm/submit.sh SCENE SPP PARTS OUT [sbatch flags...]
#
# Environment passed on to the jobs: RENDEQ (path of the rendeq binary on the
# nodes, default `rendeq`), CHECKPOINT_EVERY, RENDER_FLAGS (see
# render-part.sbatch). OUT must be on a file system the nodes share.
set -euo pipefail
if [[ $# -lt 4 ]]; then
    sed -n '2,10p' "$0" >&2
    exit 2
fi
scene=$(realpath "$1") spp=$2 parts=$3 out=$4
shift 4
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(realpath "$out")
export SCENE="$scene" SPP="$spp" PARTS="$parts" OUT="$out"
array=$(sbatch --parsable --array="0-$((parts - 1))" --export=ALL \
    --output="$out/part-%a.log" "$@" "$here/render-part.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --export=ALL \
    --output="$out/merge.log" "$@" "$here/merge.sbatch")
merge=${merge%%;*}
echo "$array $merge"
