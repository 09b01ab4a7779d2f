#!/bin/bash
# Renders one tile of a frame (or one frame of a range) per array task with `radiant` from
# PATH, into OUT_DIR on the shared filesystem:
#
#   sbatch --array=0-7 deploy/slurm/radiant-render.sbatch OUT_DIR SCENE [render options…]
#
# Task K of an array of N renders tile K/N into OUT_DIR/tile-K.exr (the tile count is the
# array's: SLURM_ARRAY_TASK_COUNT). With RADIANT_FRAMES=1 in the environment
# (`sbatch --export=ALL,RADIANT_FRAMES=1 --array=0-239 …`), task K renders frame K whole into
# OUT_DIR/frame-KKKK.exr instead; pass `--frames`-free options (the task adds `--frame K`).
#
# Merge the tiles once the array is done, in a job that waits for it:
#
#   jid=$(sbatch --parsable --array=0-7 deploy/slurm/radiant-render.sbatch out scene.toml --shading path --spp 1024)
#   sbatch --dependency=afterok:$jid deploy/slurm/radiant-merge.sbatch out out/frame.exr
#
# Memory: ask for what one task's scene needs (docs/guide/farm.md has measured peaks).
#SBATCH --job-name=radiant-render
#SBATCH --output=%x-%A_%a.out
#SBATCH --ntasks=1
set -euo pipefail

if [ "$#" -lt 2 ]; then
    echo "usage: sbatch --array=0-(N-1) $0 OUT_DIR SCENE [render options…]" >&2
    exit 2
fi
out=$1
scene=$2
shift 2
k=${SLURM_ARRAY_TASK_ID:?"run me as an array job: sbatch --array=0-(N-1) $0 …"}
n=${SLURM_ARRAY_TASK_COUNT:?"run me as an array job: sbatch --array=0-(N-1) $0 …"}
mkdir -p "$out"
if [ "${RADIANT_FRAMES:-0}" = 1 ]; then
    exec radiant render "$scene" "$@" --frame "$k" -o "$out/frame-####.exr"
fi
exec radiant render "$scene" "$@" --tile "$k/$n" -o "$out/tile-$k.exr"
