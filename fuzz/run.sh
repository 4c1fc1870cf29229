#!/usr/bin/env bash
# Runs one fuzz target of idapbc-codegen (see fuzz/README.md).
#
#   fuzz/run.sh json_pipeline  [-runs=1000000 ...libFuzzer flags]
#   fuzz/run.sh graph_pipeline [-runs=1000000 ...]
#
# The corpus (fuzz/corpus/<target>, not committed) is seeded on every run with the real models
# (controller/model/*.json), the codegen test fixtures and fuzz/seeds/*.json, so a fresh
# clone starts from valid graphs. Needs cargo-fuzz (`cargo install cargo-fuzz`) and a nightly
# toolchain (`cargo +nightly`); without one, RUSTC_BOOTSTRAP=1 on stable works too.
set -euo pipefail
cd "$(dirname "$0")"
here="$(pwd)"
target="${1:?usage: fuzz/run.sh json_pipeline|graph_pipeline [libFuzzer flags]}"
shift
corpus="$here/corpus/$target"
mkdir -p "$corpus"
# (graph_pipeline decodes any bytes into a graph: the same files are as good a start as any.)
for m in ../controller/model/*.json; do
    cp "$m" "$corpus/seed-model-$(basename "$m")"
done
for f in ../codegen/tests/fixtures/*.json seeds/*.json; do
    cp "$f" "$corpus/seed-$(basename "$f")"
done
toolchain="${FUZZ_TOOLCHAIN:-+nightly}"
# The code under test forbids `unsafe`, so AddressSanitizer finds little here; `none` runs
# about twice as fast (FUZZ_SANITIZER=address for the default of cargo-fuzz).
sanitizer="${FUZZ_SANITIZER:-none}"
exec cargo "$toolchain" fuzz run --sanitizer "$sanitizer" "$target" "$corpus" -- \
    -dict="$here/json.dict" -timeout=20 -rss_limit_mb=4096 "$@"
