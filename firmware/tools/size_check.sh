#!/bin/sh
# Print the flash and RAM use of an ELF image from its section sizes, and fail when a limit is
# exceeded. Flash: everything loaded into flash (vectors, code, constants, .data's initial
# values). RAM: .data + .bss + the reserved stack.
# usage: size_check.sh SIZE_TOOL ELF FLASH_LIMIT RAM_LIMIT
set -eu
size_tool=$1 elf=$2 flash_limit=$3 ram_limit=$4
"$size_tool" -A -d "$elf" | awk -v elf="$elf" -v flash_limit="$flash_limit" -v ram_limit="$ram_limit" '
    $1 == ".isr_vector" || $1 == ".text" || $1 == ".ARM.exidx" || $1 == ".rodata" {
        flash += $2; flash_parts = flash_parts sprintf(" %s %d", $1, $2) }
    $1 == ".data" { flash += $2; ram += $2; flash_parts = flash_parts sprintf(" .data %d", $2)
                    ram_parts = ram_parts sprintf(" .data %d", $2) }
    $1 == ".bss" || $1 == ".stack" { ram += $2; ram_parts = ram_parts sprintf(" %s %d", $1, $2) }
    END {
        printf "%s\n", elf
        printf "  flash: %6d bytes (%4.1f%% of the %d-byte limit):%s\n", flash, 100 * flash / flash_limit, flash_limit, flash_parts
        printf "  ram:   %6d bytes (%4.1f%% of the %d-byte limit):%s\n", ram, 100 * ram / ram_limit, ram_limit, ram_parts
        printf "SIZE flash=%d ram=%d flash_limit=%d ram_limit=%d\n", flash, ram, flash_limit, ram_limit
        bad = 0
        if (flash > flash_limit) { printf "error: flash use %d exceeds the %d-byte limit\n", flash, flash_limit; bad = 1 }
        if (ram > ram_limit) { printf "error: RAM use %d exceeds the %d-byte limit\n", ram, ram_limit; bad = 1 }
        exit bad
    }'
