#!/usr/bin/env bash
# Size report of an MCU image against its budgets; exits 1 when one is exceeded.
#   size-report.sh IMAGE.elf FLASH_BUDGET RAM_BUDGET
# flash = everything loaded into flash: .isr_vector .text .rodata .ARM.* init arrays + .data's
#         initial values; RAM = DTCM: .data + .bss + .stack. Ethernet DMA memory (.eth_dma, D2
#         SRAM3) is reported on its own line: it is outside the 64 KiB DTCM budget by design.
set -euo pipefail
ELF=$1; FLASH_BUDGET=$2; RAM_BUDGET=$3
SIZE=${SIZE:-arm-none-eabi-size}
"$SIZE" -A "$ELF" | awk -v fb="$FLASH_BUDGET" -v rb="$RAM_BUDGET" -v elf="$(basename "$ELF")" '
  $1 ~ /^\.(isr_vector|text|ARM\.extab|ARM\.exidx|preinit_array|init_array|fini_array)$/ { flash += $2 }
  $1 == ".data" { flash += $2; ram += $2 }
  $1 == ".bss" || $1 == ".stack" { ram += $2 }
  $1 == ".eth_dma" { eth += $2 }
  $1 == ".text" { text = $2 }
  $1 == ".bss" { bss = $2 }
  $1 == ".stack" { stack = $2 }
  END {
    printf "size report %s\n", elf
    printf "  flash %7d / %7d bytes (%5.1f%%)  (.text+.rodata %d)\n", flash, fb, 100 * flash / fb, text
    printf "  RAM   %7d / %7d bytes (%5.1f%%)  (.bss %d, stack %d)\n", ram, rb, 100 * ram / rb, bss, stack
    if (eth > 0) printf "  ETH DMA RAM (D2 SRAM3, non-cacheable) %d bytes\n", eth
    bad = 0
    if (flash > fb) { printf "FAIL: flash %d > budget %d\n", flash, fb; bad = 1 }
    if (ram > rb) { printf "FAIL: RAM %d > budget %d\n", ram, rb; bad = 1 }
    exit bad
  }'
