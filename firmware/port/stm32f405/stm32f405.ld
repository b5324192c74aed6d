/* firmware/port/stm32f405/stm32f405.ld: memory map of the STM32F405RG (RM0090 section 2.3,
 * datasheet DS8626 figure 18): 1 MB flash at 0x08000000, 128 KB SRAM1+SRAM2 at 0x20000000 and
 * 64 KB core-coupled memory at 0x10000000. Data, bss and the main stack live in SRAM: QEMU 7.2's
 * netduinoplus2 (Debian 12) does not map the CCM, and the self-test must run there; the CCM is
 * declared so a later board-only image can place its stack there (zero wait states, no DMA).
 * No heap section exists: nothing may allocate (see CMakeLists.txt for the link-time refusal of
 * malloc/new). */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

__stack_size = 8K;

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : ALIGN(4)
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .data : ALIGN(4)
  {
    __data_start = .;
    *(.ramfunc .ramfunc.*)  /* code that must run from SRAM: flash_param_storage.cpp's erase wait */
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > SRAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > SRAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_bottom = .;
    . = . + __stack_size;
    __stack_top = .;
  } > SRAM

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu.attributes) }
}
