#!/usr/bin/env bash
# One iida_step on the Cortex-M4F, in QEMU's mps2-an386 under -icount shift=0: the generated f32
# Rust (with the float-only kernels, and with libm as before) against CasADi's float C (as
# CasADi writes it, and with sinf/cosf/logf), over the host benchmark's 1024 states. Prints the
# table of BENCHMARKS.md ("Cortex-M4F"): SysTick ticks per step (median, worst) minus the bare
# loop, the Cortex-M4 cycles per step (min, median, max: the executed trace weighted by
# bench/m4/cycles.py, bench/m4/trace.py), flash and RAM of each step; the same ours-against-
# CasADi's-float-C rows for iwp, furuta and nxt; the `ours_recip*` rows (every system's step with
# the opt-in, inexact reciprocals pass: a measured proposal, build.rs); the divisions of each
# law; the llvm-mca cross-check (bench/m4/mca.py). Usage: bench/m4/run.sh [OUT_DIR] (default target/m4);
# the cross build goes to $IDAPBC_M4_TARGET_DIR (default target/cross).
# Prints `skipped: <why>` and exits 0 without the cross tools (scripts/setup-cross.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
out=${1:-target/m4}
# The cross build's target directory (IDAPBC_M4_TARGET_DIR, default target/cross).
cross=${IDAPBC_M4_TARGET_DIR:-$root/target/cross}
mkdir -p "$out"
out=$(cd "$out" && pwd)
if ! why=$(scripts/setup-cross.sh --check 2>&1); then
  echo "skipped: $why"
  exit 0
fi
scripts/setup-python.sh
c="$out/casadi"
mkdir -p "$c"
cflags=(-O2 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -ffunction-sections -fdata-sections)
newlib=$(dirname "$(arm-none-eabi-gcc "${cflags[@]}" -print-file-name=libm.a)")
libgcc=$(dirname "$(arm-none-eabi-gcc "${cflags[@]}" -print-libgcc-file-name)")
echo "C: arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion) ${cflags[*]}; newlib $newlib"
# One step's object with exactly the newlib (libm, libc for errno) and libgcc (soft double)
# members it needs, resolved now (ld -r): the Rust side's compiler-builtins also exports sin,
# sinf, … (the libm crate's), which must not stand in for newlib's.
lib() { # lib NAME SOURCE.c: libcasadi_NAME.a
  arm-none-eabi-gcc "${cflags[@]}" -I"$(dirname "$2")" -c "$2" -o "$c/$1.o"
  arm-none-eabi-ld -r -o "$c/$1_all.o" "$c/$1.o" -L"$newlib" -L"$libgcc" \
    --start-group -lm -lc -lgcc --end-group
  rm -f "$c/libcasadi_$1.a"
  arm-none-eabi-ar rcs "$c/libcasadi_$1.a" "$c/$1_all.o"
}
for system in uips iwp furuta nxt; do
  mkdir -p "$c/$system"
  .venv/bin/python bench/casadi_c.py --float --system "$system" --out "$c/$system"
  # The float-math variant: the same C with the float functions for the double math calls.
  sed -E 's/\b(sin|cos|tan|atan|log|exp|sqrt)\(/\1f(/g' "$c/$system/iida_step_casadi.c" \
    > "$c/$system/iida_step_casadi_fmath.c"
  if [ "$system" = uips ]; then
    # The cart-pole: also as CasADi writes it (double sin, cos, log).
    sed 's/\bcasadi_iida_step\b/casadi_iida_step_double/g' "$c/uips/iida_step_casadi.c" > "$c/uips/double.c"
    lib double "$c/uips/double.c"
    sed 's/\bcasadi_iida_step\b/casadi_iida_step_float/g' "$c/uips/iida_step_casadi_fmath.c" > "$c/uips/float.c"
    lib float "$c/uips/float.c"
  else
    sed 's/\bcasadi_iida_step\b/casadi_iida_step_float/g' "$c/$system/iida_step_casadi_fmath.c" > "$c/$system/float.c"
    lib "float_$system" "$c/$system/float.c"
  fi
done
(cd bench/m4 && IDAPBC_M4_CASADI_DIR="$c" \
  RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR="$cross" \
  /usr/bin/cargo build --release --locked)
bins="$cross/thumbv7em-none-eabihf/release"
for b in bare ours ours_libm casadi_double casadi_float \
         ours_iwp casadi_float_iwp ours_furuta casadi_float_furuta ours_nxt casadi_float_nxt \
         ours_recip ours_recip_iwp ours_recip_furuta ours_recip_nxt; do
  # Instructions: SysTick under -icount shift=0.
  qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nodefaults -display none -nic none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$bins/$b" > "$out/$b.txt"
  cp "$bins/$b" "$out/$b.elf"
  # Cycles: the executed trace of every state once, weighted by the cycle table (cycles.py).
  python3 bench/m4/trace.py "$out/$b.elf" "$out/$b.trace.json"
done
python3 bench/m4/report.py "$out"
python3 bench/m4/mca.py "$out"
