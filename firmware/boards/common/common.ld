/* Section layout shared by the boards' linker scripts (each defines MEMORY FLASH/RAM and STACK_SIZE). */
ENTRY(Reset_Handler)
SECTIONS
{
  .isr_vector : { _svectors = .; KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text .text.*) *(.rodata .rodata.*) . = ALIGN(4); } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
  _sidata = LOADADDR(.data);
  .data : { . = ALIGN(4); _sdata = .; *(.data .data.*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { . = ALIGN(4); _sbss = .; *(.bss .bss.* COMMON) . = ALIGN(4); _ebss = .; } > RAM
  /* kept across a reset: neither loaded nor zeroed by Reset_Handler (a reset does not clear SRAM; power-on leaves
   * it undefined, so whoever keeps something here must recognise its own valid contents) */
  .noinit (NOLOAD) : { . = ALIGN(4); *(.noinit .noinit.*) . = ALIGN(4); } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); _sstack = .; . = . + STACK_SIZE; . = ALIGN(8); _estack = .; } > RAM
}
