#!/usr/bin/env bash
# Every frame of a long sequence, not only the frames next to a tracking anchor (issue 11).
#   scripts/experiments/epoch-sweep.sh SCENE [SIZE] [FRAMES] [-- "RENDER-VARIANT" ...]
# A variant is a quoted list of `pixtrace render` options ("" = the defaults), e.g.
#   scripts/experiments/epoch-sweep.sh checker 128 96 "" "--tracking-epoch 64" "--jitter halton"
# Renders each variant's G-buffer over frames 0:FRAMES with handles of T/2 (so every output
# frame gathers a whole window of T), filters every frame with the defaults and prints
# one Markdown row per variant: PSNR of the mean MSE over all frames, over the frames whose
# window lies inside one 32-frame epoch and over those whose window straddles two, and the
# worst 4-frame run; then 16-spp supersampling's. The reference is $REF_SPP spp (1024),
# seed 1001; the G-buffer seed is $SEED (3). References live in $REFS, the rest in $WORK.
# WINDOW (16) is the filter's T, with T/2 handles; SS_SPP (16) the supersampling row's rate.
set -euo pipefail
scene="$1"; size="${2:-128}"; frames="${3:-96}"; shift 3 || shift $#
variants=("$@"); [ ${#variants[@]} -gt 0 ] || variants=("")
P="${PIXTRACE:-build/bin/pixtrace}"
seed="${SEED:-3}"; refspp="${REF_SPP:-1024}"; window="${WINDOW:-16}"; ss="${SS_SPP:-16}"
work="${WORK:-build/experiments/epoch-sweep/$scene-$size-seed$seed}"
refs="${REFS:-build/experiments/epoch-sweep/$scene-$size-refs-$refspp}"
common=(--width "$size" --height "$size" --quiet)
mkdir -p "$work" "$refs"
[ -f "$refs/ref/reference.json" ] || "$P" reference "$scene" --frames "0:$frames" --spp "$refspp" --seed 1001 "${common[@]}" --out "$refs/ref" >/dev/null
[ -f "$refs/ss$ss/reference.json" ] || "$P" reference "$scene" --frames "0:$frames" --spp "$ss" "${common[@]}" --out "$refs/ss$ss" >/dev/null

# rows DIR -> "all | one epoch | two epochs | worst run" from per-frame MSEs
rows() {
  "$P" eval "$1" "$refs/ref" --frames "0:$frames" --json "$work/eval.json" >/dev/null 2>&1
  python3 - "$work/eval.json" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))
mse = {f["frame"]: f["mse"] for f in d["frames"]}
db = lambda v: "%.2f" % (10 * math.log10(1 / (sum(v) / len(v))))
# A window [t-8, t+7] lies in one 32-frame epoch when t-8 and t+7 share t // 32.
one = [m for t, m in mse.items() if (t - 8) // 32 == (t + 7) // 32]
two = [m for t, m in mse.items() if (t - 8) // 32 != (t + 7) // 32]
frames = sorted(mse)
worst = max(range(len(frames) - 3), key=lambda k: sum(mse[frames[k + j]] for j in range(4)))
run = [mse[frames[worst + j]] for j in range(4)]
print(" | ".join([db(list(mse.values())), db(one) if one else "-", db(two) if two else "-",
                  "%s (%d-%d)" % (db(run), frames[worst], frames[worst + 3])]))
PY
}

echo "| $scene ${size}x${size}, T=$window, frames 0-$((frames - 1)) | all | window in one epoch | window across two | worst 4 frames | filter s/frame |"
echo "|---|---:|---:|---:|---:|---:|"
for v in "${variants[@]}"; do
  name="${v:-default}"; dir="$work/T$window-$(echo "$name" | tr -c 'a-zA-Z0-9' '_')"
  read -r -a args <<<"$v"
  [ -f "$dir/gbuffer/manifest.json" ] || "$P" render "$scene" --frames "0:$frames" --handles "$((window / 2))" --seed "$seed" "${args[@]}" "${common[@]}" --out "$dir/gbuffer" >/dev/null
  start=$(date +%s.%N)
  "$P" filter "$dir/gbuffer" --window "$window" --quiet --out "$dir/filtered" >/dev/null
  secs=$(python3 -c "print('%.3f' % (($(date +%s.%N) - $start) / $frames))")
  echo "| $name | $(rows "$dir/filtered") | $secs |"
done
echo "| SS $ss spp | $(rows "$refs/ss$ss") | |"
