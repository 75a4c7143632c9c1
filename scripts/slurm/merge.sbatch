#!/usr/bin/env bash
#SBATCH --job-name=rendeq-merge
# Merges the parts a render-part.sbatch array wrote (OUT/part-*.state) into
# OUT/merged.exr, OUT/merged.png and OUT/merged.state. Submitted by submit.sh
# with --dependency=afterok on the array, so it runs once every part is done.
set -euo pipefail
: "${OUT:?}"
exec "${RENDEQ:-rendeq}" merge "$OUT"/part-*.state -o "$OUT/merged.exr" \
    --state "$OUT/merged.state"
