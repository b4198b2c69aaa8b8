#!/bin/sh
# cross_size.sh PREFIX ELF SIZES_O VOLUME LIB_OBJ... - `make cross-size`:
# sizes of the float-free Cortex-M4 build, and its checks (non-zero exit):
#  - no floating-point routine linked (soft-float helpers, libm);
#  - library code (.text + .rodata linked into the image) < 64 KiB;
#  - sizeof(dctvol_decoder) + sizeof(dctvol_renderer) < 256 KiB.
set -e
P=$1 ELF=$2 SZ=$3 VOL=$4
shift 4
fail=0

echo "== library objects (arm-none-eabi-size; before --gc-sections) =="
"${P}size" -t "$@"
echo
echo "== linked image $ELF =="
"${P}size" "$ELF"
volbytes=$(wc -c < "$VOL" | tr -d ' ')

# library code actually linked: sizes of the text/rodata symbols that come
# from lib/ (the linker map names the object of every input section)
libcode=$(awk '
  function hex(x,  i, v) { x = tolower(x); sub(/^0x/, "", x); v = 0
    for (i = 1; i <= length(x); i++) v = v * 16 + index("0123456789abcdef", substr(x, i, 1)) - 1
    return v }
  /^Linker script and memory map/ { on = 1 }
  !on { next }
  /^ \.(text|rodata)[^ ]* *$/ { getline; if ($0 ~ /\/lib\/[a-z_0-9]+\.o/) s += hex($2); next }
  /^ \.(text|rodata)[^ ]* +0x/ { if ($0 ~ /\/lib\/[a-z_0-9]+\.o/) s += hex($3) }
  END { print s + 0 }' "${ELF%.elf}.map")
echo "library code and constants linked: $libcode bytes (limit 65536); embedded .dcv: $volbytes bytes"
if [ "$libcode" -ge 65536 ] || [ "$libcode" -eq 0 ]; then
  echo "FAIL: library code $libcode bytes is not below 64 KiB"; fail=1
fi

dec=$(printf '%d' "0x$("${P}nm" -S "$SZ" | awk '$4 == "m4_sizeof_decoder" { print $2 }')")
ren=$(printf '%d' "0x$("${P}nm" -S "$SZ" | awk '$4 == "m4_sizeof_renderer" { print $2 }')")
tot=$((dec + ren))
echo "sizeof(dctvol_decoder) = $dec, sizeof(dctvol_renderer) = $ren, total $tot bytes (limit 262144)"
if [ -z "$dec" ] || [ -z "$ren" ] || [ "$tot" -ge 262144 ]; then
  echo "FAIL: decoder + renderer state $tot bytes is not below 256 KiB"; fail=1
fi

# floating-point routines: EABI soft-float helpers, libgcc's *sf*/*df*
# routines, and libm's functions
fp=$("${P}nm" "$ELF" | awk '{ print $NF }' | grep -E \
  '^(__aeabi_(f|d|[a-z0-9]*2f|[a-z0-9]*2d|[a-z0-9]*f2|[a-z0-9]*d2|fcmp|dcmp)|__.*(sf|df)[0-9]|__.*(sf|df)(si|di|ti)|__.*(sf|df)$|(sin|cos|tan|pow|log|log2|log10|exp|exp2|sqrt|floor|ceil|round|fabs|ldexp|frexp|fmod|atan|atan2|hypot)f?$)' \
  || true)
if [ -n "$fp" ]; then
  echo "FAIL: floating-point routines linked:"; echo "$fp"; fail=1
else
  echo "floating-point routines linked: none (checked with ${P}nm)"
fi
exit $fail
