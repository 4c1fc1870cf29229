#!/usr/bin/env bash
# Build the Python package (python/: maturin + PyO3, abi3) and install it into .venv, with the
# pinned maturin of python/requirements-build.txt. Run by scripts/test.sh before the package's
# tests; a user runs `pip install ./python` instead (which fetches maturin itself).
# The Rust build goes to $CARGO_TARGET_DIR (default: target/, shared with the workspace).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-python.sh
req=python/requirements-build.txt
stamp=.venv/.requirements-build.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
  echo "$want" > "$stamp"
fi
# Without build isolation, pip's maturin backend runs the `maturin` of .venv/bin.
export PATH="$PWD/.venv/bin:$PATH"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
start=$(date +%s)
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-build-isolation \
  --force-reinstall --no-deps ./python
echo "setup-python-package: idapbc installed into .venv ($(( $(date +%s) - start )) s)"
