#!/usr/bin/env bash
# The farm's scaling on one machine: a path-traced frame as 1, 2, 4 and 8 tiles, each tile a
# process of its own (run one after another, as separate nodes would each run one), then
# merged. Prints, per split, the tasks' total wall time, the time each spent rendering, the
# overhead per task (process start, scene load, BVH build, writing the part) and its peak
# resident memory, and checks that the merge equals the single render byte for byte.
#
#   docs/results/farm-scaling.sh BINARY SCENE [render options…]
#
# e.g. docs/results/farm-scaling.sh target/release/radiant helmet.toml --shading path --spp 64 --width 320 --height 320 --backend cpu
set -euo pipefail
bin=$(realpath "$1"); scene=$2; shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
t() { /usr/bin/time -f "%e %M" -o "$work/time" "$@" > "$work/log" 2>&1; cat "$work/time"; }
render_ms() { grep -oE 'ray tracing \(path\): [0-9.]+ ms' "$work/log" | grep -oE '[0-9.]+ ms' | cut -d' ' -f1; }
read -r wall rss < <(t "$bin" render "$scene" "$@" -o "$work/single.exr")
single_render=$(render_ms)
echo "single process: wall $wall s, rendering $(echo "$single_render / 1000" | bc -l | xargs printf %.2f) s, peak RSS $((rss / 1024)) MB"
echo "| tiles | tasks' total wall (s) | rendering, all tasks (s) | overhead per task (s) | peak RSS per task (MB) | merge (s) | merged = single |"
echo "|---:|---:|---:|---:|---:|---:|---|"
for n in 1 2 4 8; do
    total=0; rendering=0; peak=0
    for k in $(seq 0 $((n - 1))); do
        read -r w r < <(t "$bin" render "$scene" "$@" --tile "$k/$n" -o "$work/tile-$n-$k.exr")
        ms=$(render_ms)
        total=$(echo "$total + $w" | bc -l)
        rendering=$(echo "$rendering + $ms / 1000" | bc -l)
        [ "$r" -gt "$peak" ] && peak=$r
    done
    read -r mw _ < <(t "$bin" merge "$work"/tile-$n-*.exr -o "$work/merged-$n.exr")
    same=$(cmp -s "$work/single.exr" "$work/merged-$n.exr" && echo yes || echo NO)
    overhead=$(echo "($total - $rendering) / $n" | bc -l)
    printf "| %d | %.2f | %.2f | %.2f | %d | %.2f | %s |\n" "$n" "$total" "$rendering" "$overhead" $((peak / 1024)) "$mw" "$same"
done
