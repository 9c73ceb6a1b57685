#!/usr/bin/env bash
# The paper's Figure 10 on `teapot-shadow` (the teapot stops at frame 24): shadow-region
# PSNR for --reshade never/auto/always and 16-spp supersampling, the share of samples
# re-shaded, and crops of the shadow into docs/images/.
#   scripts/experiments/reshade-figure.sh [SIZE]
set -euo pipefail
size="${1:-128}"
P="${PIXTRACE:-build/bin/pixtrace}"
work="${WORK:-build/experiments/reshade-$size}"
frames=(20 22 24 26 28 30)
mkdir -p "$work" docs/images
common=(--width "$size" --height "$size" --quiet)
[ -f "$work/gbuffer/manifest.json" ] || "$P" render teapot-shadow --frames 0:48 "${common[@]}" --out "$work/gbuffer" >/dev/null
[ -f "$work/ref/reference.json" ] || "$P" reference teapot-shadow --frames 20:31 --spp 1024 "${common[@]}" --out "$work/ref" >/dev/null
[ -f "$work/ss16/reference.json" ] || "$P" reference teapot-shadow --frames 20:31 --spp 16 --seed 7 "${common[@]}" --out "$work/ss16" >/dev/null
for mode in never auto always; do
  "$P" filter "$work/gbuffer" --window 16 --reshade "$mode" --frames 20:31 --quiet --out "$work/$mode" >/dev/null
done
psnr() { "$P" eval "$1/frame_$(printf %06d "$2").exr" "$work/ref/frame_$(printf %06d "$2").exr" --mask "$work/mask-$2.png" --json "$work/e.json" >/dev/null
         python3 -c "import json;print('%.2f' % json.load(open('$work/e.json'))['overall']['psnr'])"; }
header="| shadow-region PSNR (dB) |"; rule="|---|"
for f in "${frames[@]}"; do header="$header frame $f |"; rule="$rule---:|"; "$P" mask "$work/gbuffer" --frame "$f" --kind shadow --out "$work/mask-$f.png" --quiet; done
echo "$header"; echo "$rule"
for method in never auto always ss16; do
  row="| $method |"
  for f in "${frames[@]}"; do row="$row $(psnr "$work/$method" "$f") |"; done
  echo "$row"
done
for mode in never auto always; do
  python3 -c "import json;j=json.load(open('$work/$mode/filter.json'));t=sum(f['traced'] for f in j['frames']);r=sum(f['reshaded'] for f in j['frames']);s=sum(f['seconds'] for f in j['frames']);print('reshade %-6s: %.1f%% of traced samples re-shaded, %.3f s per frame' % ('$mode', 100.0*r/t, s/len(j['frames'])))"
done
# Crops: reference, never, auto for a moving frame and two after the stop.
crop="$((size * 12 / 64)),$((size * 20 / 64)),$((size * 40 / 64)),$((size * 22 / 64))"
for f in 22 26 30; do
  n=$(printf %06d "$f")
  "$P" montage "$work/ref/frame_$n.exr" "$work/never/frame_$n.exr" "$work/auto/frame_$n.exr" --crop "$crop" --scale 3 \
    --reference "$work/ref/frame_$n.exr" --out "docs/images/teapot-shadow-frame$f.png" --quiet
done
