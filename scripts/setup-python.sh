#!/usr/bin/env bash
# Create (or refresh) .venv with the pinned Python packages: the design engine's, and those the
# Python package's tests use (python-control, dask.distributed).
# Idempotent: it reinstalls only when python-design/requirements.txt changes.
set -euo pipefail
cd "$(dirname "$0")/.."
req=python-design/requirements.txt
stamp=.venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ -x .venv/bin/python ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
echo "$want" > "$stamp"
echo "setup-python: .venv ready ($(.venv/bin/python -c 'import casadi; print("casadi", casadi.__version__)'))"
