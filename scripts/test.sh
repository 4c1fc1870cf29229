#!/usr/bin/env bash
# Every test: the Python design tests, the drift check of every committed model JSON, the
# Cortex-M4F cross build of the firmware (when scripts/setup-cross.sh can install its tools),
# and cargo test for the whole workspace (with the QEMU exchange test of the firmware and the
# exhaustive tests of the f32 kernels).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-python.sh
echo "== pytest (python-design)"
.venv/bin/python -m pytest -q python-design
echo "== drift check: every controller/model/<system>.json against a fresh generation"
for json in controller/model/*.json; do
  system=$(basename "$json" .json)
  (cd python-design && ../.venv/bin/python -m idapbc_design --model "$system" --quiet --check "../$json")
done
echo "== drift check: the f32 kernels' constants (codegen/src/kernels/f32.rs) against a fresh fit"
.venv/bin/python codegen/src/kernels/fit.py --check codegen/src/kernels/f32.rs | tail -1
echo "== cross build of the firmware for the Cortex-M4F (thumbv7em-none-eabihf), no-f64 check"
# The QEMU exchange test (examples/pil/tests/exchange.rs, in cargo test below) must run when the
# cross build did; without the tools both print `skipped: <why>`.
pil_required=0
if why=$(scripts/setup-cross.sh 2>&1); then
  echo "$why"
  rc=0
  scripts/cross.sh || rc=$?
  case $rc in
    0) pil_required=1 ;;
    2) ;;
    *) exit "$rc" ;;
  esac
else
  echo "skipped: the cross build and the QEMU exchange: $why"
fi
echo "== cargo test --workspace"
IDAPBC_PIL_REQUIRED=$pil_required cargo test --workspace --locked
echo "== no_std build of the example firmware (no default features)"
cargo build -p idapbc-firmware --no-default-features --locked
