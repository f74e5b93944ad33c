#!/usr/bin/env bash
# Fuzzes envelope decoding + validation with libFuzzer (clang, ASan, UBSan) for FUZZ_SECONDS (20):
# a separate clang build in build-fuzz/, seeded by make_fuzz_corpus. Exit status non-zero on a crash.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-20}
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DDEMLAB_FUZZ=ON -DDEMLAB_NATIVE=OFF -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz --target envelope_fuzzer make_fuzz_corpus >> build-fuzz.log 2>&1 || { tail -50 build-fuzz.log; exit 1; }
corpus=build-fuzz/corpus
mkdir -p "$corpus"
build-fuzz/tests/make_fuzz_corpus "$corpus"
build-fuzz/tests/envelope_fuzzer -max_total_time="$seconds" -max_len=4096 -print_final_stats=1 "$corpus" 2>&1 | tail -12
