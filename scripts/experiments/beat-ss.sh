#!/usr/bin/env bash
# The filter's estimator variants against supersampling at equal sample count (issue 11).
#   scripts/experiments/beat-ss.sh SCENE [SIZE] [-- FILTER-VARIANT ...]
# A variant is a quoted list of `pixtrace filter` options ("" = the defaults), e.g.
#   scripts/experiments/beat-ss.sh checker 128 "" "--temporal-weight tent" "--window-ends clip"
# Prints one Markdown row per variant: PSNR over the mid frames 16-19, over the end frames
# 0-1 and 38-39 of a 40-frame sequence, and over the silhouette band of the mid frames;
# then the same for supersampling at 8, 16 and 32 spp. The reference is $REF_SPP spp with a
# seed of its own (1001); the G-buffer is rendered with $JITTER jitter (default: the
# renderer's default, lattice64), seed $SEED (default 3). The filter
# runs at its default window (T = 16) unless a variant sets --window. The references and
# the supersampled images do not depend on the jitter, so every jitter of one scene and
# size shares them ($REFS); the G-buffer, masks and filtered frames live in $WORK.
# REF_SPP (default 1024) lowers the reference's rate for expensive scenes (pond: 256).
# HANDLES (default 0) renders that many handle frames beyond each end of the 40 frames.
set -euo pipefail
scene="$1"; size="${2:-128}"; shift 2 || shift $#
variants=("$@"); [ ${#variants[@]} -gt 0 ] || variants=("")
P="${PIXTRACE:-build/bin/pixtrace}"
jitter="${JITTER:-lattice64}"
seed="${SEED:-3}"  # the G-buffer's; another seed gets a work dir of its own
handles="${HANDLES:-0}"
work="${WORK:-build/experiments/beat-ss/$scene-$size-$jitter${SEED:+-seed$SEED}${HANDLES:+-handles$HANDLES}}"
refspp="${REF_SPP:-1024}"
refs="${REFS:-build/experiments/beat-ss/$scene-$size-refs${REF_SPP:+-$REF_SPP}}"
mid=16:20; starts=0:2; ends=38:40
common=(--width "$size" --height "$size" --quiet)
mkdir -p "$work" "$refs"
[ -f "$work/gbuffer/manifest.json" ] || "$P" render "$scene" --frames 0:40 --handles "$handles" --jitter "$jitter" --seed "$seed" "${common[@]}" --out "$work/gbuffer" >/dev/null
for r in "$mid" "$starts" "$ends"; do
  d="$refs/ref-${r/:/-}"
  [ -f "$d/reference.json" ] || "$P" reference "$scene" --frames "$r" --spp "$refspp" --seed 1001 "${common[@]}" --out "$d" >/dev/null
done
for f in 16 17 18 19; do
  [ -f "$work/mask-$f.png" ] || "$P" mask "$work/gbuffer" --frame "$f" --kind silhouette --out "$work/mask-$f.png" >/dev/null
done

psnr() {  # psnr OUT REF FRAMES -> PSNR of the mean MSE
  "$P" eval "$1" "$2" --frames "$3" --json "$work/eval.json" 2>/dev/null >/dev/null
  python3 -c "import json;print('%.2f' % json.load(open('$work/eval.json'))['overall']['psnr'])"
}
band() {  # band OUT -> PSNR of the mean MSE over the silhouette band of frames 16-19
  local mses=()
  for f in 16 17 18 19; do
    "$P" eval "$1" "$refs/ref-16-20" --frames "$f:$((f + 1))" --mask "$work/mask-$f.png" --json "$work/eval.json" 2>/dev/null >/dev/null
    mses+=("$(python3 -c "import json;print(json.load(open('$work/eval.json'))['overall']['meanMse'])")")
  done
  python3 -c "import math,sys;m=sum(map(float,sys.argv[1:]))/4;print('%.2f' % (10*math.log10(1/m)))" "${mses[@]}"
}

echo "| $scene ${size}x${size} | mid 16-19 | start 0-1 | end 38-39 | silhouette band | filter s/frame |"
echo "|---|---:|---:|---:|---:|---:|"
for v in "${variants[@]}"; do
  name="${v:-default}"; out="$work/filter-$(echo "$name" | tr -c 'a-zA-Z0-9' '_')"
  read -r -a args <<<"$v"
  start=$(date +%s.%N)
  "$P" filter "$work/gbuffer" --frames "$mid" "${args[@]}" --quiet --out "$out-mid" >/dev/null
  secs=$(python3 -c "print('%.3f' % (($(date +%s.%N) - $start) / 4))")
  "$P" filter "$work/gbuffer" --frames "$starts" "${args[@]}" --quiet --out "$out-start" >/dev/null
  "$P" filter "$work/gbuffer" --frames "$ends" "${args[@]}" --quiet --out "$out-end" >/dev/null
  echo "| filter $name | $(psnr "$out-mid" "$refs/ref-16-20" "$mid") | $(psnr "$out-start" "$refs/ref-0-2" "$starts") |" \
       "$(psnr "$out-end" "$refs/ref-38-40" "$ends") | $(band "$out-mid") | $secs |"
done
for N in 8 16 32; do
  d="$refs/ss-$N"
  [ -f "$d/reference.json" ] || "$P" reference "$scene" --frames "$mid" --spp "$N" "${common[@]}" --out "$d" >/dev/null
  s8=; e8=
  if [ "$N" = 8 ]; then  # the end frames' own difficulty, to compare the filter's ends with
    for r in "$starts" "$ends"; do
      [ -f "$d-${r/:/-}/reference.json" ] || "$P" reference "$scene" --frames "$r" --spp 8 "${common[@]}" --out "$d-${r/:/-}" >/dev/null
    done
    s8=$(psnr "$d-0-2" "$refs/ref-0-2" "$starts"); e8=$(psnr "$d-38-40" "$refs/ref-38-40" "$ends")
  fi
  echo "| SS $N spp | $(psnr "$d" "$refs/ref-16-20" "$mid") | $s8 | $e8 | $(band "$d") | |"
done
