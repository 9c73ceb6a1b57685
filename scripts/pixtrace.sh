#!/usr/bin/env bash
# One entry point for a newcomer and for CI:
#   scripts/pixtrace.sh demo   install what is missing, build, run `pixtrace demo`
#   scripts/pixtrace.sh test   install what is missing, build, run the whole test suite
#                              (Release build, then a sanitizer build of the fast subset)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
jobs="${PIXTRACE_JOBS:-$(nproc)}"

build() {  # build <dir> [cmake args...]
  local dir="$1"; shift
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

bash scripts/install-deps.sh

case "${1:-}" in
  demo)
    build build -DPIXTRACE_BUILD_TESTS=OFF -DPIXTRACE_BUILD_BENCH=OFF
    ./build/bin/pixtrace demo --out build/demo
    ;;
  test)
    build build
    (cd build && ctest --output-on-failure -j "$jobs" --timeout 900)
    # AddressSanitizer + UndefinedBehaviorSanitizer over the tests labelled by name as
    # unit tests (formats, scene, metrics, filter pieces): the slow image-quality tests
    # are left to the Release run to keep CI inside its time limit.
    build build-asan -DPIXTRACE_SANITIZE=ON -DPIXTRACE_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
    (cd build-asan && ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure -j "$jobs" --timeout 900 \
        -R "${PIXTRACE_SANITIZE_TESTS:-^(GBuffer|Scene|Metrics|Kernel|Flow|Manifest|Cli|Camera|Jitter|Files)}")
    ;;
  *)
    echo "usage: $0 demo|test" >&2
    exit 2
    ;;
esac
