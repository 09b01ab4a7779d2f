#!/bin/bash
# Merges the tiles an array of radiant-render.sbatch wrote into OUT_DIR into one image
# (.exr or .png), after the array has finished:
#
#   sbatch --dependency=afterok:$jid deploy/slurm/radiant-merge.sbatch OUT_DIR OUT_DIR/frame.exr
#
# `radiant merge` refuses a set with a missing, overlapping or mismatched tile, naming it, so
# a failed or re-run task cannot slip into the image.
#SBATCH --job-name=radiant-merge
#SBATCH --output=%x-%j.out
#SBATCH --ntasks=1
set -euo pipefail

if [ "$#" -lt 2 ]; then
    echo "usage: sbatch --dependency=afterok:JOB $0 OUT_DIR OUTPUT [merge options…]" >&2
    exit 2
fi
out=$1
output=$2
shift 2
exec radiant merge "$out"/tile-*.exr -o "$output" "$@"
