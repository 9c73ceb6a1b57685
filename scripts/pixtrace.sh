#!/usr/bin/env bash
# One entry point for a newcomer and for CI:
#   scripts/pixtrace.sh demo   install what is missing, build, run `pixtrace demo`
#   scripts/pixtrace.sh test   the same, then the whole test suite (Release build), then the
#                              whole suite again under ASan + UBSan with leak detection, then
#                              20 s of libFuzzer on each reader (scripts/fuzz.sh)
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
    build build -DPIXTRACE_BUILD_TESTS=ON -DPIXTRACE_BUILD_BENCH=ON
    ./build/bin/pixtrace demo --quiet --out build/demo
    (cd build && ctest --output-on-failure -j "$jobs" --timeout 900)
    # The installed package, used by a program outside the project (find_package(pixtrace CONFIG)).
    rm -rf build/package
    cmake --install build --prefix build/package/install >/dev/null
    cmake -S tests/package -B build/package/consumer -G Ninja -DCMAKE_PREFIX_PATH="$here/build/package/install" >/dev/null
    cmake --build build/package/consumer
    ./build/package/consumer/consumer build/package/work
    # The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer, with leak
    # detection (about 5 minutes on 2 cores after the build). PIXTRACE_SANITIZE_TESTS=REGEX
    # narrows it for a quick local run.
    build build-asan -DPIXTRACE_SANITIZE=ON -DPIXTRACE_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
    (cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure \
        -j "$jobs" --timeout 900 -R "${PIXTRACE_SANITIZE_TESTS:-.}")
    # libFuzzer over the four readers of untrusted input: a clang build (a few minutes) and
    # 20 s per target; any crash, sanitizer report or stray exception fails the run.
    bash scripts/fuzz.sh "${PIXTRACE_FUZZ_SECONDS:-20}"
    ;;
  *)
    echo "usage: $0 demo|test" >&2
    exit 2
    ;;
esac
