/* QEMU's mps2-an500 (Cortex-M7): ZBT SSRAM1, 4 MiB at 0x0, stands in for flash (vectors, code, constants
 * and the initial values of .data); ZBT SSRAM2/3, 4 MiB at 0x20000000, is the RAM (.data, .bss, stack).
 * No heap region: nothing may allocate (the link refuses malloc and operator new, see CMakeLists.txt). */
ENTRY(vi_m7_reset)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_BYTES = 64K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : { *(.text*) *(.glue_7) *(.glue_7t) } > FLASH
  .rodata : { *(.rodata*) . = ALIGN(8); } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : { __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) __init_array_end = .; } > FLASH

  .data : { . = ALIGN(8); __data_start = .; *(.data*) . = ALIGN(8); __data_end = .; } > RAM AT > FLASH
  __data_load = LOADADDR(.data);
  .bss (NOLOAD) : { . = ALIGN(8); __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(8); __bss_end = .; } > RAM

  .stack (NOLOAD) : { . = ALIGN(8); __stack_limit = .; . += STACK_BYTES; __stack_top = .; } > RAM
}
