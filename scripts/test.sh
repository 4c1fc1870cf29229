#!/usr/bin/env bash
# Every test: the Python design tests, the drift check of every committed model JSON, and cargo
# test for the whole workspace.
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
echo "== cargo test --workspace"
cargo test --workspace --locked
echo "== no_std build of the example firmware (no default features)"
cargo build -p idapbc-firmware --no-default-features --locked
