#!/usr/bin/env bash
# Install what the Cortex-M4F cross build and the QEMU runs need, when it is missing.
#
#   rustc-web, rust-web-src   Debian's rustc (1.85 here) with its library source: `-Zbuild-std=core`
#                              for thumbv7em-none-eabihf (the rustup toolchain has no thumb target)
#   cargo-web                 the cargo of the same release (/usr/bin/cargo)
#   gcc-arm-none-eabi,        arm-none-eabi-ld links the Rust binaries (rust-lld is not shipped),
#   libnewlib-arm-none-eabi   arm-none-eabi-gcc + newlib build the CasADi side of the benchmark
#   qemu-system-arm           the mps2-an386 machine (Cortex-M4 with FPU)
#
# Idempotent: installs only what is missing. As root it runs apt-get; otherwise it prints the
# command to run and exits 1. Exit 0 means every tool below is there and works.
# `scripts/setup-cross.sh --check` only checks (never installs) and prints what is missing.
set -euo pipefail

# The binaries the cross build uses, and the package that provides each.
tools=(
  "/usr/bin/rustc:rustc-web"
  "/usr/bin/cargo:cargo-web"
  "/usr/bin/arm-none-eabi-gcc:gcc-arm-none-eabi"
  "/usr/bin/arm-none-eabi-ld:gcc-arm-none-eabi"
  "/usr/bin/arm-none-eabi-size:gcc-arm-none-eabi"
  "/usr/bin/arm-none-eabi-objdump:gcc-arm-none-eabi"
  "/usr/bin/qemu-system-arm:qemu-system-arm"
)

missing_packages() {
  local pkgs=() t bin pkg
  for t in "${tools[@]}"; do
    bin=${t%%:*}
    pkg=${t#*:}
    [ -x "$bin" ] || pkgs+=("$pkg")
  done
  # The library source of rustc-web (for -Zbuild-std) and newlib (libm.a, libc.a).
  local sysroot
  if [ -x /usr/bin/rustc ]; then
    sysroot=$(/usr/bin/rustc --print sysroot)
    [ -f "$sysroot/lib/rustlib/src/rust/library/core/Cargo.toml" ] || pkgs+=(rust-web-src)
  else
    pkgs+=(rust-web-src)
  fi
  [ -f /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/libm.a ] \
    || [ -f /usr/lib/arm-none-eabi/lib/thumb/v7e-m+fp/hard/libm.a ] \
    || pkgs+=(libnewlib-arm-none-eabi)
  printf '%s\n' "${pkgs[@]}" | sort -u | grep -v '^$' || true
}

check_only=false
[ "${1:-}" = "--check" ] && check_only=true

missing=$(missing_packages)
if [ -n "$missing" ]; then
  # shellcheck disable=SC2086
  list=$(echo $missing)
  if $check_only; then
    echo "setup-cross: missing Debian packages: $list"
    exit 1
  fi
  if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "setup-cross: missing Debian packages: $list"
    echo "setup-cross: install them with: sudo apt-get install --no-install-recommends $list"
    exit 1
  fi
  echo "setup-cross: installing $list"
  export DEBIAN_FRONTEND=noninteractive
  # shellcheck disable=SC2086
  if ! apt-get install -y -q --no-install-recommends $list >/tmp/setup-cross-apt.log 2>&1; then
    apt-get update -q >>/tmp/setup-cross-apt.log 2>&1 || true
    # shellcheck disable=SC2086
    if ! apt-get install -y -q --no-install-recommends $list >>/tmp/setup-cross-apt.log 2>&1; then
      tail -5 /tmp/setup-cross-apt.log
      echo "setup-cross: apt-get install failed (log: /tmp/setup-cross-apt.log)"
      exit 1
    fi
  fi
  missing=$(missing_packages)
  if [ -n "$missing" ]; then
    # shellcheck disable=SC2086
    echo "setup-cross: still missing after apt-get: $(echo $missing)"
    exit 1
  fi
fi

# Smoke checks: the tools run.
/usr/bin/rustc --version >/dev/null
/usr/bin/qemu-system-arm -machine help | grep -q '^mps2-an386' || {
  echo "setup-cross: this qemu-system-arm has no mps2-an386 machine"
  exit 1
}
$check_only || echo "setup-cross: ready ($(/usr/bin/rustc --version), $(/usr/bin/arm-none-eabi-gcc -dumpversion 2>/dev/null | sed 's/^/arm-none-eabi-gcc /'), $(/usr/bin/qemu-system-arm --version | head -1))"
