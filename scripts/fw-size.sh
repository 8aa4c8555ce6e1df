#!/usr/bin/env bash
# Prints flash and RAM use of firmware images and checks budgets. Args: ELF:FLASH_MAX:RAM_MAX (empty = no budget).
# Flash = .isr_vector + .text + .ARM.exidx + .data (load image); RAM = .data + .bss + .noinit + .stack.
set -euo pipefail
status=0
printf '%-34s %10s %10s\n' "firmware image" "flash (B)" "RAM (B)"
for arg in "$@"; do
  IFS=: read -r elf fmax rmax <<<"$arg"
  read -r flash ram < <(arm-none-eabi-size -A "$elf" | awk '
    $1==".isr_vector"||$1==".text"||$1==".ARM.exidx" {f+=$2}
    $1==".data" {f+=$2; r+=$2}
    $1==".bss"||$1==".noinit"||$1==".stack" {r+=$2}
    END {print f+0, r+0}')
  board=$(basename "$(dirname "$elf")")/$(basename "$elf")
  note=""
  if [ -n "$fmax" ]; then
    note="budget ${fmax} / ${rmax}"
    if [ "$flash" -gt "$fmax" ] || [ "$ram" -gt "$rmax" ]; then note="$note  OVER BUDGET"; status=1; fi
  fi
  printf '%-34s %10s %10s  %s\n' "$board" "$flash" "$ram" "$note"
done
exit $status
