#!/usr/bin/env bash
# The firmware for the Cortex-M4F: builds examples/board-mps2 for thumbv7em-none-eabihf with
# Debian's rustc-web (core from its library source, -Zbuild-std) and links it with GNU ld
# (cortex-m-rt's link.x + memory.x). The image holds every system (controller/model/<name>.json);
# for each, it checks on the disassembly that no soft-double routine is reachable from one
# control period (scripts/no-f64.py on `board_period_<name>`), and that the check does see the
# f64 code of Model::new (reachable from `main`).
#
#   scripts/cross.sh            the image: target/cross/thumbv7em-none-eabihf/release/board
#   scripts/cross.sh --model FILE.json
#                               the image of that model file's law alone (the same checks):
#                               target/cross-law/thumbv7em-none-eabihf/release/board, from the
#                               f32 file that `idapbc codegen --float f32` writes for it into
#                               target/firmware-law/<name>.rs (<name> the file's `model`);
#                               nothing tracked is written. It prints the two paths last.
#
# --model builds `idapbc` (the host's cargo, profile $IDAPBC_PIL_PROFILE, default release) to
# generate the law. Without the cross tools (scripts/setup-cross.sh) it prints
# `skipped: <why>` and exits 2.
set -euo pipefail
model=
case $# in
  0) ;;
  2) [ "$1" = --model ] || { echo "usage: scripts/cross.sh [--model FILE.json]" >&2; exit 64; }
     model=$(realpath -e -- "$2") || { echo "cross: no model file $2" >&2; exit 1; } ;;
  *) echo "usage: scripts/cross.sh [--model FILE.json]" >&2; exit 64 ;;
esac
cd "$(dirname "$0")/.."
root=$(pwd)
if ! why=$(scripts/setup-cross.sh --check 2>&1); then
  echo "skipped: $why"
  exit 2
fi
if [ -z "$model" ]; then
  (cd examples/board-mps2 && RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR="$root/target/cross" \
    /usr/bin/cargo build --release --locked -q)
  elf="$root/target/cross/thumbv7em-none-eabihf/release/board"
  periods=()
  for json in controller/model/*.json; do
    periods+=("board_period_$(basename "$json" .json)")
  done
else
  name=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["model"])' "$model") || {
    echo "cross: $model: not a model file (no \"model\" name)"
    exit 1
  }
  law="$root/target/firmware-law/$name.rs"
  mkdir -p "$root/target/firmware-law"
  cargo run --profile "${IDAPBC_PIL_PROFILE:-release}" --locked -q -p idapbc -- \
    codegen --model "$model" --float f32 --out "$law.new"
  # Replaced only when it changed: the builds that include it (the image, the pil host side)
  # are then not redone.
  if cmp -s "$law.new" "$law"; then rm "$law.new"; else mv "$law.new" "$law"; fi
  # Its own target directory, so that the shipped image stays where the tests look for it.
  (cd examples/board-mps2 && RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR="$root/target/cross-law" \
    IDAPBC_FIRMWARE_LAW="$law" /usr/bin/cargo build --release --locked -q --features model-law)
  elf="$root/target/cross-law/thumbv7em-none-eabihf/release/board"
  periods=("board_period_$name")
fi
arm-none-eabi-size "$elf"
for period in "${periods[@]}"; do
  python3 scripts/no-f64.py "$elf" "$period"
done
python3 scripts/no-f64.py "$elf" main --expect-f64 >/dev/null || {
  echo "cross: scripts/no-f64.py found no soft-double code reachable from main (Model::new's f64 hoisting): the check is blind"
  exit 1
}
if [ -n "$model" ]; then
  echo "cross: law $law"
  echo "cross: image $elf"
fi
