/* m4.ld - memory map of QEMU's mps2-an386 (Cortex-M4): 4 MiB of code memory
 * at 0, 4 MiB of RAM at 0x20000000. Used by mk/embedded.mk for
 * examples/embedded/m4_render.c, which provides the vector table. */
MEMORY
{
    CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(m4_reset)
SECTIONS
{
    .text : {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    m4_sidata = LOADADDR(.data);
    .data : {
        m4_sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        m4_edata = .;
    } > RAM AT > CODE
    .bss (NOLOAD) : {
        m4_sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        m4_ebss = .;
    } > RAM
    m4_estack = ORIGIN(RAM) + LENGTH(RAM);
}
