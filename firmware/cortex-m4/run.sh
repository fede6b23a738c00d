#!/usr/bin/env bash
# Builds the Cortex-M4F firmware, prints its section sizes, runs it under QEMU (mps2-an386,
# -icount shift=0). Exit status: non-zero if the build fails, QEMU does not complete within
# the timeout, or the firmware reports FAIL (semihosting exit code 1).
# Needs: qemu-system-arm, binutils-arm-none-eabi (arm-none-eabi-size), rustup target
# thumbv7em-none-eabihf.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release
elf=target/thumbv7em-none-eabihf/release/nanoservo-firmware-cortex-m4
if command -v arm-none-eabi-size >/dev/null; then
  arm-none-eabi-size -A "$elf" | awk '$1 ~ /^\.(vector_table|text|rodata|data|bss|uninit)$/ {print "section", $1, $2}'
  arm-none-eabi-size -B "$elf"
else
  echo "arm-none-eabi-size not found: section sizes not printed" >&2
fi
timeout 300 cargo run --release
