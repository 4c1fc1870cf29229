#!/usr/bin/env bash
# Processor in the loop: a scenario case with the firmware on the Cortex-M4F (QEMU's
# mps2-an386) at every sample, against the host build of the same f32 loop.
#
#   scripts/pil.sh <scenario> --case N [--duration S] --out DIR [--actuator NAME] [--rate HZ]
#
# <scenario> is what `idapbc simulate` takes (a shipped name such as cs2, exp, furuta-cs2, or a
# TOML file). Builds the image (scripts/cross.sh, with its no-f64 check; its output goes to
# standard error; for a TOML that says `model = "FILE.json"`, scripts/cross.sh --model FILE.json,
# the image of that file's f32 law, which the host side is then built with too:
# IDAPBC_FIRMWARE_LAW), then runs the `pil` binary of tools/pil, which simulates the scenario's
# plant with a zero-order hold, exchanges one sample per period with the firmware, writes
# DIR/<scenario>-case<N>.csv (the columns of `idapbc simulate`), and prints as its last line
# the largest voltage difference against the host's software in the loop. docs/firmware.md §6.
#
# Without the cross tools (scripts/setup-cross.sh) it prints `skipped: <why>` and exits 2.
# IDAPBC_PIL_PROFILE picks the cargo profile of the host side (default release; scripts/test.sh
# uses dev, which `cargo test` has just built).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# A scenario file's model file (`model = ...`, relative to the TOML), if it names one. A file
# this cannot read is left to the pil binary, which says what is wrong with it.
model=
if [ -f "${1:-}" ]; then
  model=$(python3 - "$1" 2>/dev/null <<'PY'
import os, sys, tomllib
with open(sys.argv[1], "rb") as f:
    m = tomllib.load(f).get("model")
print(os.path.join(os.path.dirname(sys.argv[1]), m) if isinstance(m, str) else "")
PY
  ) || model=
fi
rc=0
if [ -z "$model" ]; then
  "$root/scripts/cross.sh" >&2 || rc=$?
else
  # Its last two lines name the generated law and the image.
  built=$("$root/scripts/cross.sh" --model "$model") || rc=$?
  printf '%s\n' "$built" >&2
fi
case $rc in
  0) ;;
  2) exit 2 ;;
  *) exit "$rc" ;;
esac
# The host side holds a model file's law only when the scenario is that file's (unset, as
# `cargo test` builds it, otherwise: a change of the variable rebuilds tools/pil).
unset IDAPBC_FIRMWARE_LAW
if [ -n "$model" ]; then
  export IDAPBC_FIRMWARE_LAW IDAPBC_BOARD_ELF
  IDAPBC_FIRMWARE_LAW=$(sed -n 's/^cross: law //p' <<<"$built")
  IDAPBC_BOARD_ELF=$(sed -n 's/^cross: image //p' <<<"$built")
fi
# Relative paths (--out, a scenario file) stay relative to the caller's directory.
exec cargo run --profile "${IDAPBC_PIL_PROFILE:-release}" --locked -q \
  --manifest-path "$root/Cargo.toml" -p idapbc-pil --bin pil -- "$@"
