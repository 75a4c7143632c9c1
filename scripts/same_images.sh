#!/usr/bin/env bash
# Renders every bundled scene (scenes/*.toml, and the benchmark scenes of
# scenes/bench/ but the million-triangle one) with two rendeq binaries, at
# every strategy and both integrators, and rasterizes each with every
# shading method, both lighting models and the radiometric mode; it reports
# any image that is not the same bits. A restructuring that claims to change nothing must pass this.
#
#   scripts/same_images.sh OLD_BINARY NEW_BINARY [SPP] [RESOLUTION]
#
# SPP defaults to 4 and RESOLUTION to 64x48 (small, so the run takes a minute
# or two); exit 0 when every pair is identical, 1 otherwise. "The same bits"
# is the pixels of every channel, as NEW's `rendeq info` hashes them (the
# headers differ: they name the build that wrote them).
set -euo pipefail
old=$1 new=$2 spp=${3:-4} res=${4:-64x48}
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
differ=0 total=0
# compares the pair of images tagged $1
same() {
  total=$((total + 1))
  if [[ "$("$new" info "$out/old-$1.exr" | grep '^pixels')" != \
        "$("$new" info "$out/new-$1.exr" | grep '^pixels')" ]]; then
    echo "DIFFER: $1"
    differ=1
  fi
}
for scene in "$root"/scenes/*.toml "$root"/scenes/bench/*.toml; do
  name=$(basename "$scene" .toml)
  [[ $name == *million* ]] && continue
  for strategy in mis nee bsdf; do
    for integrator in path simple; do
      tag="$name-$strategy-$integrator"
      for which in old new; do
        bin=${!which}
        "$bin" render "$scene" --spp "$spp" --resolution "$res" --seed 7 \
          --strategy "$strategy" --integrator "$integrator" \
          -o "$out/$which-$tag.exr" --png "$out/$which-$tag.png" >/dev/null 2>&1 ||
          { echo "FAIL to render: $which $tag"; differ=1; }
      done
      same "$tag"
    done
  done
  for shading in flat gouraud phong; do
    for extra in "--model phong" "--model blinn-phong --supersampling 2" \
      "--radiometric --area-lights point"; do
      tag="$name-raster-$shading-${extra// /_}"
      for which in old new; do
        bin=${!which}
        # shellcheck disable=SC2086 # $extra is several flags
        "$bin" raster "$scene" --shading "$shading" $extra --resolution "$res" \
          -o "$out/$which-$tag.exr" >/dev/null 2>&1 ||
          { echo "FAIL to rasterize: $which $tag"; differ=1; }
      done
      same "$tag"
    done
  done
done
echo "$total images compared"
exit $differ
