#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang, -fsanitize=fuzzer,address,undefined) into
# build-fuzz/ and runs each for a bounded time.
#
#   scripts/fuzz.sh [seconds] [target...]   default: 30 s for each of the four targets
#
# Seeds come from pixtrace's own output (build-fuzz/fuzz/fuzz_seeds writes a tiny rendered
# sequence, the built-in scenes as JSON and data/gltf with its embedded images shrunk to 4x4
# pixels, since decoding a 1024x1024 JPEG took 0.11 s of every execution); they are written
# afresh each run, and the corpus grows in build-fuzz/corpus/<target>. A glTF corpus grown
# from the older seeds: build-fuzz/fuzz/fuzz_seeds --tiny-images build-fuzz/corpus/fuzz_gltf,
# then merge it into a fresh directory (fuzz_gltf -merge=1 NEW build-fuzz/seeds/fuzz_gltf OLD). A finding (crash, sanitizer report, exception other than
# pixtrace::Error, a run over 10 s) is saved as build-fuzz/crashes/<target>/crash-* (or
# timeout-*, oom-*) and makes this script exit 1. Replay one with
#   build-fuzz/fuzz/<target> build-fuzz/crashes/<target>/crash-...
# PIXTRACE_FUZZ_REPORT_ONLY="target..." prints those targets' findings without failing.
# A long run, e.g. overnight on every core:
#   build-fuzz/fuzz/fuzz_manifest -jobs=$(nproc) -workers=$(nproc) -max_total_time=28800 \
#       -timeout=10 -rss_limit_mb=4096 -artifact_prefix=build-fuzz/crashes/fuzz_manifest/ \
#       build-fuzz/corpus/fuzz_manifest
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
seconds="${1:-30}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_gbuffer_frame fuzz_manifest fuzz_scene_json fuzz_gltf)
jobs="${PIXTRACE_JOBS:-$(nproc)}"

CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPIXTRACE_FUZZ=ON \
  -DPIXTRACE_BUILD_TESTS=OFF -DPIXTRACE_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "$jobs" --target fuzz_seeds "${targets[@]}"

export ASAN_OPTIONS="detect_leaks=0:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
seeds=build-fuzz/seeds
rm -rf "$seeds"
./build-fuzz/fuzz/fuzz_seeds "$seeds"

failed=()
for target in "${targets[@]}"; do
  corpus="build-fuzz/corpus/$target"
  crashes="build-fuzz/crashes/$target"
  mkdir -p "$corpus" "$crashes"
  echo "fuzz: $target for ${seconds} s"
  # New inputs go to the corpus; the seeds stay as they are. Messages of rejected inputs
  # (stderr of the target) are not findings, so only libFuzzer's summary is kept.
  if ! "./build-fuzz/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
      -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" "$seeds/$target" \
      >"build-fuzz/$target.log" 2>&1; then
    if [[ " ${PIXTRACE_FUZZ_REPORT_ONLY:-} " == *" $target "* ]]; then
      echo "fuzz: $target has a finding (reported only, PIXTRACE_FUZZ_REPORT_ONLY)"
    else
      failed+=("$target")
    fi
    grep -E "ERROR|SUMMARY|finding|Test unit written" "build-fuzz/$target.log" | head -20 || true
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "build-fuzz/$target.log" | tr '\n' ' ' || true
  echo "corpus $(ls "$corpus" | wc -l) inputs"
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]} (see build-fuzz/crashes/)" >&2
  exit 1
fi
echo "fuzz: no findings"
