#!/usr/bin/env bash
# The firmware for the Cortex-M4F: builds examples/board-mps2 for thumbv7em-none-eabihf with
# Debian's rustc-web (core from its library source, -Zbuild-std) and links it with GNU ld
# (cortex-m-rt's link.x + memory.x). The image holds every system (controller/model/<name>.json);
# for each, it checks on the disassembly that no soft-double routine is reachable from one
# control period (scripts/no-f64.py on `board_period_<name>`), and that the check does see the
# f64 code of Model::new (reachable from `main`).
#
#   scripts/cross.sh            the image: target/cross/thumbv7em-none-eabihf/release/board
#
# Without the cross tools (scripts/setup-cross.sh) it prints `skipped: <why>` and exits 2.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
if ! why=$(scripts/setup-cross.sh --check 2>&1); then
  echo "skipped: $why"
  exit 2
fi
(cd examples/board-mps2 && RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR="$root/target/cross" \
  /usr/bin/cargo build --release --locked -q)
elf="$root/target/cross/thumbv7em-none-eabihf/release/board"
arm-none-eabi-size "$elf"
for json in controller/model/*.json; do
  python3 scripts/no-f64.py "$elf" "board_period_$(basename "$json" .json)"
done
python3 scripts/no-f64.py "$elf" main --expect-f64 >/dev/null || {
  echo "cross: scripts/no-f64.py found no soft-double code reachable from main (Model::new's f64 hoisting): the check is blind"
  exit 1
}
