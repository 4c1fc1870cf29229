#!/usr/bin/env bash
# One iida_step on the Cortex-M4F, in QEMU's mps2-an386 under -icount shift=0: the generated f32
# Rust (with the float-only kernels, and with libm as before) against CasADi's float C (as
# CasADi writes it, and with sinf/cosf/logf), over the host benchmark's 1024 states. Prints the
# table of BENCHMARKS.md ("Cortex-M4F"): SysTick ticks per step (median, worst) minus the bare
# loop, flash and RAM of each step. Usage: bench/m4/run.sh [OUT_DIR] (default target/m4).
# Prints `skipped: <why>` and exits 0 without the cross tools (scripts/setup-cross.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
out=${1:-target/m4}
mkdir -p "$out"
out=$(cd "$out" && pwd)
if ! why=$(scripts/setup-cross.sh --check 2>&1); then
  echo "skipped: $why"
  exit 0
fi
scripts/setup-python.sh
c="$out/casadi"
mkdir -p "$c"
.venv/bin/python bench/casadi_c.py --float --out "$c"
# The sinf/cosf/logf variant: the same C with the float functions for the three calls.
sed -E 's/\b(sin|cos|log)\(/\1f(/g' "$c/iida_step_casadi.c" > "$c/iida_step_casadi_fmath.c"
cflags=(-O2 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -ffunction-sections -fdata-sections)
arm-none-eabi-gcc "${cflags[@]}" -Dcasadi_iida_step=casadi_iida_step_double -I"$c" \
  -c "$c/iida_step_casadi.c" -o "$c/double.o"
arm-none-eabi-gcc "${cflags[@]}" -Dcasadi_iida_step=casadi_iida_step_float -I"$c" \
  -c "$c/iida_step_casadi_fmath.c" -o "$c/float.o"
newlib=$(dirname "$(arm-none-eabi-gcc "${cflags[@]}" -print-file-name=libm.a)")
libgcc=$(dirname "$(arm-none-eabi-gcc "${cflags[@]}" -print-libgcc-file-name)")
echo "C: arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion) ${cflags[*]}; newlib $newlib"
# Each step with exactly the newlib (libm, libc for errno) and libgcc (soft double) members it
# needs, resolved now (ld -r): the Rust side's compiler-builtins also exports sin, sinf, … (the
# libm crate's), which must not stand in for newlib's.
for v in double float; do
  arm-none-eabi-ld -r -o "$c/${v}_all.o" "$c/$v.o" -L"$newlib" -L"$libgcc" \
    --start-group -lm -lc -lgcc --end-group
  rm -f "$c/libcasadi_$v.a"
  arm-none-eabi-ar rcs "$c/libcasadi_$v.a" "$c/${v}_all.o"
done
(cd bench/m4 && IDAPBC_M4_CASADI_DIR="$c" \
  RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR="$root/target/cross" \
  /usr/bin/cargo build --release --locked)
bins="$root/target/cross/thumbv7em-none-eabihf/release"
for b in bare ours ours_libm casadi_double casadi_float; do
  qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nodefaults -display none -nic none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$bins/$b" > "$out/$b.txt"
  cp "$bins/$b" "$out/$b.elf"
done
python3 bench/m4/report.py "$out"
