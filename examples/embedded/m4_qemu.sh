#!/bin/sh
# m4_qemu.sh ELF HOST_PROGRAM - `make m4-qemu`: run the Cortex-M4 image under
# QEMU's mps2-an386 board with semihosting and check that it prints the same
# image hash as the same program built for the host (bit-identical fixed path).
# Debian: qemu-system-arm.
set -e
ELF=$1 HOST=$2
want=$("$HOST")
got=$(timeout 120 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -kernel "$ELF" 2>&1)
echo "host: $want"
echo "M4:   $got"
if [ "$got" != "$want" ]; then
  echo "FAIL: the M4 image differs from the host's"
  exit 1
fi
echo "M4 under QEMU and host agree bit for bit"
