/* m7.ld - memory of QEMU's mps2-an500 (Cortex-M7): code and constants in ZBT SSRAM1 at 0, data,
 * bss and the stack in ZBT SSRAM2/3 at 0x20000000 (both RAM; QEMU loads every section of the ELF
 * where it is linked, so nothing is copied at start). */
MEMORY
{
    CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(m7_reset)
SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > CODE
    .text : { *(.text .text.*) *(.glue_7 .glue_7t) } > CODE
    .rodata : { *(.rodata .rodata.*) } > CODE
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE
    .data : { *(.data .data.*) } > RAM
    .bss (NOLOAD) : { __bss_start = .; *(.bss .bss.* COMMON) . = ALIGN(4); __bss_end = .; } > RAM
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
