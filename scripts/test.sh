#!/usr/bin/env bash
# Every test: the Python design tests, the drift check of every committed model JSON, the
# Cortex-M4F cross build of the firmware (when scripts/setup-cross.sh can install its tools),
# cargo test for the whole workspace (with the QEMU exchange test of the firmware, the
# exhaustive tests of the f32 kernels and the certificates of idapbc-verify), the worked
# example (examples/linear-cart) end to end, the Python package's tests (python/tests, after
# building its wheel into .venv: python-control interop, a Monte Carlo on a dask LocalCluster)
# and its example script (examples/python), the interval enclosures against mpmath, and four short
# processor-in-the-loop runs (the last on the law of a model file, examples/linear-cart, that
# no Rust code names).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-python.sh
echo "== pytest (python-design)"
.venv/bin/python -m pytest -q python-design
echo "== pytest (bench/m4/test_cycles.py: the Cortex-M4 cycle weighting on a hand-counted program)"
.venv/bin/python -m pytest -q bench/m4/test_cycles.py
echo "== drift check: every controller/model/<system>.json against a fresh generation"
for json in controller/model/*.json; do
  system=$(basename "$json" .json)
  (cd python-design && ../.venv/bin/python -m idapbc_design --model "$system" --quiet --check "../$json")
done
echo "== drift check: the f32 kernels' constants (codegen/src/kernels/f32.rs) against a fresh fit"
.venv/bin/python codegen/src/kernels/fit.py --check codegen/src/kernels/f32.rs | tail -1
echo "== cross build of the firmware for the Cortex-M4F (thumbv7em-none-eabihf), no-f64 check"
# The QEMU exchange test (tools/pil/tests/exchange.rs, in cargo test below) must run when the
# cross build did; without the tools both print `skipped: <why>`.
pil_required=0
cross_skipped="the cross tools are missing"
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
  cross_skipped=$why
  echo "skipped: the cross build and the QEMU exchange: $why"
fi
echo "== cargo test --workspace"
IDAPBC_PIL_REQUIRED=$pil_required cargo test --workspace --locked
echo "== the worked example (examples/linear-cart/run.sh), copied outside the repository as a user has it"
example=$(mktemp -d)
cp -r examples/linear-cart "$example/"
rm -rf "$example/linear-cart/out" "$example/linear-cart/linear_cart.json" "$example/linear-cart/linear_cart.design.md"
IDAPBC="$(pwd)/target/debug/idapbc" "$example/linear-cart/run.sh" >"$example/run.log" 2>&1 || {
  cat "$example/run.log"
  exit 1
}
grep -E '^==|^   \(' "$example/run.log"
# The copy (with the model file its run.sh designed) is kept for the processor in the loop.
trap 'rm -rf "$example"' EXIT
echo "== the Python package (python/): the wheel built and installed into .venv, its tests against the CLI"
scripts/setup-python-package.sh
# target/debug/idapbc: built by the cargo test above (the CLI's integration tests need it).
IDAPBC_BIN="${CARGO_TARGET_DIR:-target}/debug/idapbc" .venv/bin/python -m pytest -q python/tests
echo "== the Python API's example script (examples/python/quickstart.py)"
.venv/bin/python examples/python/quickstart.py
echo "== the interval enclosures of idapbc-verify against exact and mpmath oracles"
.venv/bin/python verify/oracle/enclosures.py
echo "== the firmware's embedded-hal feature: its tests, and its no_std build (no default features)"
cargo test -p idapbc-firmware --features embedded-hal --lib --test hal --locked
cargo build -p idapbc-firmware -p idapbc-pil-protocol --no-default-features --locked
cargo build -p idapbc-firmware --no-default-features --features embedded-hal --locked
echo "== processor in the loop: 2 s of cs2 case 5, furuta-cs2 case 4, nxt-cs2 case 2 and examples/linear-cart/disturbance.toml case 2, QEMU against the host"
if [ "$pil_required" = 1 ]; then
  out=target/pil-smoke
  # The last is a model file's scenario (`model = "linear_cart.json"`): scripts/pil.sh builds
  # the image of that file's law (scripts/cross.sh --model) and the host side with the same law.
  for run in "cs2 5 cs2 t,x,theta,x_dot,theta_dot,zeta,u1,v,d" \
             "furuta-cs2 4 furuta-cs2 t,theta,alpha,theta_dot,alpha_dot,zeta,u1,v,d" \
             "nxt-cs2 2 nxt-cs2 t,phi,psi,phi_dot,psi_dot,zeta,u1,v,d" \
             "$example/linear-cart/disturbance.toml 2 disturbance t,x,theta,x_dot,theta_dot,zeta,u1,v,d"; do
    read -r scenario case stem header <<<"$run"
    mkdir -p "$out"
    rm -f "$out/$stem-case$case.csv"
    # The cross build's output (already shown above) goes to the log; shown on a failure.
    if ! log=$(IDAPBC_PIL_PROFILE=dev scripts/pil.sh "$scenario" --case "$case" --duration 2 \
      --out "$out" 2>"$out/pil.stderr"); then
      echo "$log"
      cat "$out/pil.stderr"
      exit 1
    fi
    echo "$log"
    last=$(tail -1 <<<"$log")
    if [ "$last" != "max |v_PIL - v_SIL| = 0 V" ]; then
      echo "pil: $scenario case $case: '$last', expected 0 V (the firmware in QEMU gives the host loop's bits)"
      exit 1
    fi
    csv="$out/$stem-case$case.csv"
    rows=$(($(wc -l <"$csv") - 1))
    if [ "$(head -1 "$csv")" != "$header" ] || [ "$rows" != 2001 ]; then
      echo "pil: $csv: header '$(head -1 "$csv")', $rows rows; expected '$header' and 2001 rows"
      exit 1
    fi
  done
  echo "== processor in the loop: iwp-swingup, 10 s from hanging to balanced (the hand-over inside the region verify --certify --loop real proves), QEMU against the host"
  csv="$out/iwp-swingup-case1.csv"
  rm -f "$csv"
  if ! log=$(IDAPBC_PIL_PROFILE=dev scripts/pil.sh iwp-swingup --case 1 --out "$out" 2>"$out/pil.stderr"); then
    echo "$log"
    cat "$out/pil.stderr"
    exit 1
  fi
  echo "$log"
  if [ "$(tail -1 <<<"$log")" != "max |v_PIL - v_SIL| = 0 V" ] || ! grep -q "hand-over at t = " <<<"$log"; then
    echo "pil: iwp-swingup: expected a hand-over and 0 V between the firmware in QEMU and the host loop"
    exit 1
  fi
  if [ "$(head -1 "$csv")" != "t,theta,phi,theta_dot,phi_dot,zeta,u1,v,d,mode" ] \
    || [ "$(($(wc -l <"$csv") - 1))" != 10001 ] || [ "$(tail -1 "$csv" | awk -F, '{print $NF}')" != 1 ]; then
    echo "pil: $csv: header '$(head -1 "$csv")', expected 10001 rows ending in mode 1 (balancing)"
    exit 1
  fi
else
  echo "skipped: the processor-in-the-loop runs: $cross_skipped"
fi
