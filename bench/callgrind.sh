#!/usr/bin/env bash
# Instructions per iIDA-PBC step under valgrind --tool=callgrind: deterministic where wall
# time is noisy.
#
#   bench/callgrind.sh [implementation …]      (default: all; needs valgrind)
#
# For each implementation it runs the release driver `examples/callgrind.rs` at N1 and N2
# steps, takes (Ir(N2) − Ir(N1)) / (N2 − N1), which cancels start-up, set-up (Model::new,
# the states) and the process itself, and subtracts the same figure for `empty`, the bare
# loop (load a state, sum four numbers). Ir is callgrind's count of executed instructions.
# Env: N1, N2 (default 2000, 22000), CARGO_TARGET_DIR (default: target).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "callgrind.sh: valgrind is not installed" >&2; exit 1; }
N1=${N1:-2000}
N2=${N2:-22000}
target=${CARGO_TARGET_DIR:-target}
cargo build --quiet --release -p idapbc-bench --example callgrind --example callgrind_recip
bin="$target/release/examples/callgrind"
# The `_recip` variants run from a binary of their own (see examples/callgrind.rs).
bin_of() { case "$1" in *_recip) echo "${bin}_recip" ;; *) echo "$bin" ;; esac; }
all=(generated_f64_libm generated_f32_libm generated_f64_std generated_f32_std generated_f64_recip generated_f32_recip nalgebra_f64 casadi_c casadi_c_hoisted)
impls=("$@")
[ ${#impls[@]} -eq 0 ] && impls=("${all[@]}")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Ir of one run ("" when the implementation is skipped).
ir() {
  local out="$tmp/cg.out"
  if ! valgrind --tool=callgrind --callgrind-out-file="$out" "$(bin_of "$1")" "$1" "$2" >"$tmp/stdout" 2>"$tmp/stderr"; then
    grep -h "skipped" "$tmp/stderr" "$tmp/stdout" >&2 || cat "$tmp/stderr" >&2
    return 0
  fi
  sed -n 's/^summary: //p' "$out" | awk '{print $1}'
}

per_step() {
  local a b
  a=$(ir "$1" "$N1"); b=$(ir "$1" "$N2")
  [ -n "$a" ] && [ -n "$b" ] || { echo ""; return; }
  awk -v a="$a" -v b="$b" -v n1="$N1" -v n2="$N2" 'BEGIN { printf "%.1f", (b - a) / (n2 - n1) }'
}

loop=$(per_step empty)
base=""
printf '%-22s %14s %10s\n' implementation "instr/step" "vs casadi_c"
rows=()
for i in "${impls[@]}"; do
  p=$(per_step "$i")
  if [ -z "$p" ]; then
    rows+=("$i skipped")
    continue
  fi
  net=$(awk -v p="$p" -v l="$loop" 'BEGIN { printf "%.1f", p - l }')
  rows+=("$i $net")
  [ "$i" = casadi_c ] && base=$net
done
if [ -z "$base" ] && [[ ! " ${impls[*]} " =~ " casadi_c " ]]; then
  p=$(per_step casadi_c)
  [ -n "$p" ] && base=$(awk -v p="$p" -v l="$loop" 'BEGIN { printf "%.1f", p - l }')
fi
for r in "${rows[@]}"; do
  set -- $r
  if [ "$2" = skipped ]; then
    printf '%-22s %14s %10s\n' "$1" skipped -
  elif [ -n "$base" ]; then
    printf '%-22s %14s %10s\n' "$1" "$2" "$(awk -v a="$2" -v b="$base" 'BEGIN { printf "%.3f", a / b }')"
  else
    printf '%-22s %14s %10s\n' "$1" "$2" n/a
  fi
done
echo "(loop overhead subtracted: $loop instructions/step; N1=$N1, N2=$N2)"
