#!/usr/bin/env bash
# PSNR against window size T for the pixel-tracing filter, beside PSNR against samples per
# pixel for supersampling, on one scene (issue: the filter, "PSNR against window size").
#   scripts/experiments/window-curve.sh SCENE [SIZE] [JITTER]
# Prints a Markdown table. Reference: 1024 spp on 4 frames in the middle of 96 frames.
set -euo pipefail
scene="$1"; size="${2:-96}"; jitter="${3:-halton}"
P="${PIXTRACE:-build/bin/pixtrace}"
work="${WORK:-build/experiments/window-curve/$scene-$size-$jitter}"
first=46; last=50   # output frames 46..49: every window up to T=64 lies inside 0:96
mkdir -p "$work"
common=(--width "$size" --height "$size" --quiet)
psnr() { "$P" eval "$1" "$work/ref" --frames "$first:$last" --json "$work/eval.json" >/dev/null
         python3 -c "import json;print('%.2f' % json.load(open('$work/eval.json'))['overall']['psnr'])"; }
[ -f "$work/gbuffer/manifest.json" ] || "$P" render "$scene" --frames 0:96 --jitter "$jitter" "${common[@]}" --out "$work/gbuffer" >/dev/null
[ -f "$work/ref/reference.json" ] || "$P" reference "$scene" --frames "$first:$last" --spp 1024 "${common[@]}" --out "$work/ref" >/dev/null
echo "| $scene ${size}x${size}, $jitter jitter | 1 | 4 | 8 | 16 | 32 | 64 |"
echo "|---|---:|---:|---:|---:|---:|---:|"
row="| filter, window T |"
for T in 1 4 8 16 32 64; do
  "$P" filter "$work/gbuffer" --window "$T" --frames "$first:$last" --quiet --out "$work/filter-T$T" >/dev/null
  row="$row $(psnr "$work/filter-T$T") |"
done
echo "$row"
row="| supersampling, N spp |"
for N in 1 4 8 16 32 64; do
  [ -f "$work/ss-$N/reference.json" ] || "$P" reference "$scene" --frames "$first:$last" --spp "$N" --seed 7 "${common[@]}" --out "$work/ss-$N" >/dev/null
  row="$row $(psnr "$work/ss-$N") |"
done
echo "$row"
