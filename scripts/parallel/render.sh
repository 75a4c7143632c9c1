#!/usr/bin/env bash
# Renders SCENE at SPP samples per pixel as PARTS sample ranges with GNU
# parallel, on this machine or over ssh hosts, then merges them into
# OUT/merged.exr (and .png, .state). Parts already finished are skipped and
# interrupted parts resume from their checkpoints, so the same command can be
# run again after a failure.
#
#   scripts/parallel/render.sh SCENE SPP PARTS OUT [parallel flags...]
#
# e.g. `... scenes/cornell.toml 4096 16 out -S 8/host1,8/host2 --sshdelay 0.1`.
# Over ssh, every host needs rendeq (RENDEQ, default `rendeq`) and the scene at
# the same path, and OUT must be shared (NFS) or use parallel's --return.
# RENDER_FLAGS adds render flags for every part (e.g. "--resolution 1920x1080");
# THREADS sets --threads per part (default 1: one part per job slot).
set -euo pipefail
if [[ $# -lt 4 ]]; then
    sed -n '2,14p' "$0" >&2
    exit 2
fi
scene=$(realpath "$1") spp=$2 parts=$3 out=$4
shift 4
mkdir -p "$out"
out=$(realpath "$out")
rendeq=${RENDEQ:-rendeq}
flags=${RENDER_FLAGS:-}
# one command line per part: samples i*SPP/PARTS .. (i+1)*SPP/PARTS
part() {
    local i=$1 start end state resume=""
    start=$(( i * spp / parts ))
    end=$(( (i + 1) * spp / parts ))
    state="$out/part-$i.state"
    [[ -f "$state" ]] && resume="--resume $state"
    echo "$rendeq render $scene --samples $start..$end -o $out/part-$i.exr" \
        "--checkpoint $state --checkpoint-every ${CHECKPOINT_EVERY:-60s}" \
        "--threads ${THREADS:-1} $resume $flags"
}
for i in $(seq 0 $(( parts - 1 ))); do
    part "$i"
done | parallel --halt now,fail=1 --joblog "$out/parallel.log" "$@"
"$rendeq" merge "$out"/part-*.state -o "$out/merged.exr" --state "$out/merged.state"
