#!/usr/bin/env bash
# Every test: the Python design tests, the drift check of the committed JSON, and cargo test.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-python.sh
echo "== pytest (python-design)"
.venv/bin/python -m pytest -q python-design
echo "== drift check: controller/model/uips.json against a fresh generation"
(cd python-design && ../.venv/bin/python -m idapbc_design --model uips --quiet --check ../controller/model/uips.json)
echo "== cargo test --workspace"
cargo test --workspace --locked
echo "== no_std build of the example firmware (no default features)"
cargo build -p idapbc-firmware --no-default-features --locked
