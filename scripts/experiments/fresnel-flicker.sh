#!/usr/bin/env bash
# Flicker of the filter's variants on the Fresnel pattern (Figure 8; issue 11), against the
# band-limited analytic truth, frames 12-35 at 24 fps, beside 64-spp supersampling.
#   scripts/experiments/fresnel-flicker.sh [T] [-- FILTER-VARIANT ...]
# A variant is a quoted list of `pixtrace filter` options ("" = the defaults).
# KERNELS (default "box") lists the pixel filters of the 64-spp supersampling rows
# (`reference --kernel`), e.g. KERNELS="box tent gaussian" beside variants "--kernel tent".
set -euo pipefail
T="${1:-48}"; shift || true
variants=("$@"); [ ${#variants[@]} -gt 0 ] || variants=("")
P="${PIXTRACE:-build/bin/pixtrace}"
jitter="${JITTER:-lattice64}"  # the renderer's default
work="${WORK:-build/experiments/fresnel-flicker-$jitter}"
refs="${REFS:-build/experiments/fresnel-flicker-refs}"  # supersampling, shared by every jitter
size=(--width 128 --height 64)
mkdir -p "$work" "$refs"
[ -f "$work/gb/manifest.json" ] || "$P" render fresnel "${size[@]}" --jitter "$jitter" --quiet --out "$work/gb" >/dev/null
[ -d "$work/truthbl" ] || "$P" fresnel-truth "$work/gb" --band-limited --out "$work/truthbl" >/dev/null
for k in ${KERNELS:-box}; do
  d="$refs/ss64"; [ "$k" = box ] || d="$refs/ss64-$k"
  [ -f "$d/reference.json" ] || "$P" reference fresnel --frames 0:48 "${size[@]}" --spp 64 --kernel "$k" --quiet --out "$d" >/dev/null
done
row() {  # row NAME DIR
  "$P" eval "$2" "$work/truthbl" --frames 12:36 --json "$work/eval.json" >/dev/null
  python3 - "$1" "$work/eval.json" <<'EOF'
import json, sys
o = json.load(open(sys.argv[2]))['overall']
print('| %s | %.2f | %.3f | %.1e |' % (sys.argv[1], o['psnr'], o['flickerMeanAbsChange'], o['flickerBandEnergy']))
EOF
}
echo "| fresnel 128x64, frames 12-35 | PSNR dB | mean abs. frame-to-frame error change | 3-8 Hz error energy |"
echo "|---|---:|---:|---:|"
for k in ${KERNELS:-box}; do
  if [ "$k" = box ]; then row "SS 64 spp" "$refs/ss64"; else row "SS 64 spp, $k kernel" "$refs/ss64-$k"; fi
done
for v in "${variants[@]}"; do
  name="${v:-default}"; out="$work/filter-T$T-$(echo "$name" | tr -c 'a-zA-Z0-9' '_')"
  read -r -a args <<<"$v"
  "$P" filter "$work/gb" --window "$T" --frames 12:36 "${args[@]}" --quiet --out "$out" >/dev/null
  row "filter T=$T $name" "$out"
done
