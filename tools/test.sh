#!/usr/bin/env bash
# The whole test suite: bootstrap, Release build + ctest, then a bounded
# libFuzzer run of every parser fuzz target (clang build in build-fuzz/).
# Set LTD_SKIP_FUZZ=1 to skip the fuzz stage, LTD_SANITIZE=1 to run the
# suite under ASan/UBSan instead of Release. The Release tree is built with
# warnings as errors (LTD_WERROR=ON, the default here and in CI); a developer
# who needs to run the suite over a warning sets LTD_WERROR=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/bootstrap.sh
if [ "${LTD_SANITIZE:-0}" = 1 ]; then
  BUILD_DIR=build-asan bash tools/build.sh -DLTD_SANITIZE=ON -DLTD_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
  ctest --test-dir build-asan --output-on-failure -j2
else
  bash tools/build.sh -DLTD_WERROR="${LTD_WERROR:-ON}"
  ctest --test-dir build --output-on-failure -j2
fi
if [ "${LTD_SKIP_FUZZ:-0}" != 1 ] && ls tests/fuzz/*_fuzz.cpp >/dev/null 2>&1; then
  GEN=(); command -v ninja >/dev/null && GEN=(-G Ninja)
  [ -f build-fuzz/CMakeCache.txt ] || CC=clang CXX=clang++ cmake -S . -B build-fuzz "${GEN[@]}" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLTD_FUZZ=ON -DLTD_BUILD_BENCH=OFF >/dev/null
  targets=(); for f in tests/fuzz/*_fuzz.cpp; do targets+=("$(basename "$f" .cpp)"); done
  cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]}"
  for f in tests/fuzz/*_fuzz.cpp; do
    n=$(basename "$f" .cpp)
    corpus=tests/fuzz/corpus/${n%_fuzz}
    mkdir -p build-fuzz/corpus-$n
    echo "fuzz: $n for ${LTD_FUZZ_SECONDS:-60} s" >&2
    # libfreexl leaks inside itself on some malformed sheets (tests/fuzz/lsan.supp).
    LSAN_OPTIONS=suppressions=$PWD/tests/fuzz/lsan.supp ./build-fuzz/tests/$n -max_total_time="${LTD_FUZZ_SECONDS:-60}" -max_len=65536 \
      build-fuzz/corpus-$n $( [ -d "$corpus" ] && echo "$corpus" ) 2>build-fuzz/$n.log \
      || { tail -50 build-fuzz/$n.log; exit 1; }
    tail -1 build-fuzz/$n.log >&2
  done
fi
