#!/usr/bin/env bash
# Processor in the loop: a scenario case with the firmware on the Cortex-M4F (QEMU's
# mps2-an386) at every sample, against the host build of the same f32 loop.
#
#   scripts/pil.sh <scenario> --case N [--duration S] --out DIR [--actuator NAME] [--rate HZ]
#
# <scenario> is what `idapbc simulate` takes (a shipped name such as cs2, exp, furuta-cs2, or a
# TOML file). Builds the image (scripts/cross.sh, with its no-f64 check; its output goes to
# standard error), then runs the `pil` binary of tools/pil, which simulates the scenario's
# plant with a zero-order hold, exchanges one sample per period with the firmware, writes
# DIR/<scenario>-case<N>.csv (the columns of `idapbc simulate`), and prints as its last line
# the largest voltage difference against the host's software in the loop. docs/firmware.md §6.
#
# Without the cross tools (scripts/setup-cross.sh) it prints `skipped: <why>` and exits 2.
# IDAPBC_PIL_PROFILE picks the cargo profile of the host side (default release; scripts/test.sh
# uses dev, which `cargo test` has just built).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rc=0
"$root/scripts/cross.sh" >&2 || rc=$?
case $rc in
  0) ;;
  2) exit 2 ;;
  *) exit "$rc" ;;
esac
# Relative paths (--out, a scenario file) stay relative to the caller's directory.
exec cargo run --profile "${IDAPBC_PIL_PROFILE:-release}" --locked -q --manifest-path "$root/Cargo.toml" \
  -p idapbc-pil --bin pil -- "$@"
