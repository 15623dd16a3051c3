/* STM32F405RG/VG: 1 MB flash at 0x08000000, 128 KB SRAM (SRAM1 + SRAM2) at 0x20000000, 64 KB
 * CCM at 0x10000000. The image keeps to the first 64 KB of flash (sectors 0-3; the linker fails
 * beyond) and 20 KB of RAM (checked by the Makefile), so a port to an STM32F103C8-class part
 * would also fit; sector 4 (64 KB at 0x08010000) holds the persistent parameters
 * (targets/stm32f4/flash_params.c), the rest of the flash is free. CCM is declared but unused:
 * QEMU 7.2's netduinoplus2 does not map it. */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 64K
    PARAMS (r)  : ORIGIN = 0x08010000, LENGTH = 64K
    RAM (rwx)   : ORIGIN = 0x20000000, LENGTH = 128K
    CCMRAM (rw) : ORIGIN = 0x10000000, LENGTH = 64K
}

/* The stack: the worst case from -fstack-usage along the call graph, interrupts nested on top
 * (tools/stack_depth.py, run by `make stm32f4`, fails when it does not fit) was 3,008 B for the
 * control app once it was linked with LTO (the link gate, the frame handling and the record's
 * buffers inlined into app_main and poll_link), hence 3,464 B. `make stm32f4` prints today's
 * worst case and what is left (the STACK line; docs/firmware.md has the figures): the margin is
 * for what the analysis cannot see (library leaf functions counted as 0), and
 * tests/firmware/test_budget.py fails under 15 % of the worst case. */
STACK_SIZE = 3464;

SECTIONS
{
    .isr_vector : ALIGN(4)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text : ALIGN(4)
    {
        /* newlib's strlen first, should anything link it again (the control app does not since
         * session 5): it is aligned to 64 bytes, so anywhere else the padding before it (0-60
         * bytes) moved with every change of the code before it; here, right after the vector
         * table, it is the same in every build (the image sizes compare exactly) */
        *libc_nano.a:lib_a-strlen.o(.text .text.*)
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init))
        KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : ALIGN(4)
    {
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    } > FLASH

    /* The stack: counted in the RAM figure, at the bottom of RAM so that an overflow runs off
     * the start of SRAM into unmapped space and faults instead of corrupting .data/.bss. */
    .stack (NOLOAD) : ALIGN(8)
    {
        . = . + STACK_SIZE;
        . = ALIGN(8);
        _estack = .;
    } > RAM AT > RAM

    _sidata = LOADADDR(.data);

    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM AT > RAM /* load address = run address: QEMU's ELF loader would otherwise try
                      * to zero-fill .bss at an address in flash (and log rejected writes) */

}
