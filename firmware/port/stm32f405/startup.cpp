// firmware/port/stm32f405/startup.cpp: vector table (ARMv7-M section B1.5.3: initial SP, then
// the 15 system exceptions, then the STM32F405's 82 interrupts, RM0090 table 61), the reset
// handler (copy .data, zero .bss, enable the FPU, paint the stack, run static constructors, call
// main) and the fault handlers, which log the fault status registers before halting.
// Written by hand: ST's startup_stm32f405xx.s is not packaged, and C++ keeps it readable.
#include "firmware/port/stm32f405/startup.hpp"

#include <cstdint>

#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"

extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
extern std::uint32_t __stack_bottom, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

void Reset_Handler();
[[noreturn]] void Default_Handler();
void HardFault_Handler();
void MemManage_Handler();
void BusFault_Handler();
void UsageFault_Handler();
// Overridable handlers (weak definitions below); ISO C++ forbids calling main, so images define
// hip_image_main (startup.hpp).
void NMI_Handler();
void SVC_Handler();
void DebugMon_Handler();
void PendSV_Handler();
void SysTick_Handler();
void CAN1_TX_IRQHandler();
void CAN1_RX0_IRQHandler();
void CAN1_RX1_IRQHandler();
void CAN1_SCE_IRQHandler();
void USART1_IRQHandler();
void UART4_IRQHandler();
}

namespace {

using Vector = void (*)();
constexpr unsigned kIrqCount = 82;

struct VectorTable {
  std::uint32_t* initial_sp;
  Vector system[15];
  Vector irq[kIrqCount];
};

constexpr VectorTable make_table() {
  VectorTable t{&__stack_top, {}, {}};
  t.system[0] = Reset_Handler;
  t.system[1] = NMI_Handler;
  t.system[2] = HardFault_Handler;
  t.system[3] = MemManage_Handler;
  t.system[4] = BusFault_Handler;
  t.system[5] = UsageFault_Handler;
  t.system[10] = SVC_Handler;
  t.system[11] = DebugMon_Handler;
  t.system[13] = PendSV_Handler;
  t.system[14] = SysTick_Handler;
  for (auto& v : t.irq) v = Default_Handler;
  t.irq[hip::port::irq::kCan1Tx] = CAN1_TX_IRQHandler;
  t.irq[hip::port::irq::kCan1Rx0] = CAN1_RX0_IRQHandler;
  t.irq[hip::port::irq::kCan1Rx1] = CAN1_RX1_IRQHandler;
  t.irq[hip::port::irq::kCan1Sce] = CAN1_SCE_IRQHandler;
  t.irq[hip::port::irq::kUsart1] = USART1_IRQHandler;
  t.irq[hip::port::irq::kUart4] = UART4_IRQHandler;
  return t;
}

}  // namespace

[[gnu::section(".isr_vector"), gnu::used]] constinit const VectorTable g_vector_table =
    make_table();

extern "C" void Reset_Handler() {
  // No floating point before CPACR grants CP10/CP11 (ARMv7-M section B3.2.20).
  for (std::uint32_t *src = &__data_load, *dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  hip::port::reg(hip::port::core::kScbCpacr) |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  hip::port::reg(hip::port::core::kScbVtor) = reinterpret_cast<std::uintptr_t>(&g_vector_table);
  // Paint the stack below the current frame (leave 64 bytes for this function's own use).
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &__stack_bottom; p < sp - 16; ++p) *p = hip::port::kStackPaint;
  for (auto* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  hip_image_main();
  hip_port_halt(0);
}

namespace hip::port {

std::uint32_t stack_size_bytes() noexcept {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_top) -
                                    reinterpret_cast<std::uintptr_t>(&__stack_bottom));
}

std::uint32_t stack_high_water_bytes() noexcept {
  const std::uint32_t* p = &__stack_bottom;
  while (p < &__stack_top && *p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_top) -
                                    reinterpret_cast<std::uintptr_t>(p));
}

void repaint_stack() noexcept {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  // An interrupt that comes meanwhile uses the memory below sp and is done with it when the loop
  // goes on, so painting it is harmless; the margin keeps this loop's own spills.
  for (std::uint32_t* p = &__stack_bottom; p < sp - 16; ++p) *p = kStackPaint;
}

}  // namespace hip::port

extern "C" [[gnu::weak]] void hip_port_halt(int) {
  for (;;) asm volatile("wfi");  // the watchdog, if started, resets the chip
}

extern "C" void Default_Handler() {
  std::uint32_t ipsr;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  hip::port::log::put("fault: unexpected exception ");
  hip::port::log::put_u32(ipsr);
  hip::port::log::put('\n');
  hip::port::log::flush_polled();
  hip_port_halt(2);
}

// The stacked frame (r0-r3, r12, lr, pc, xpsr) is on MSP: this image never uses PSP.
extern "C" void hard_fault_report(const std::uint32_t* frame) {
  using namespace hip::port;
  log::put("fault: hard fault pc=");
  log::put_hex(frame[6]);
  log::put(" lr=");
  log::put_hex(frame[5]);
  log::put(" cfsr=");
  log::put_hex(reg(core::kScbCfsr));
  log::put(" hfsr=");
  log::put_hex(reg(core::kScbHfsr));
  log::put(" bfar=");
  log::put_hex(reg(core::kScbBfar));
  log::put('\n');
  log::flush_polled();
  hip_port_halt(3);
}

extern "C" [[gnu::naked]] void HardFault_Handler() {
  asm volatile("mrs r0, msp\n b hard_fault_report");
}
extern "C" [[gnu::naked]] void MemManage_Handler() {
  asm volatile("mrs r0, msp\n b hard_fault_report");
}
extern "C" [[gnu::naked]] void BusFault_Handler() {
  asm volatile("mrs r0, msp\n b hard_fault_report");
}
extern "C" [[gnu::naked]] void UsageFault_Handler() {
  asm volatile("mrs r0, msp\n b hard_fault_report");
}

extern "C" [[gnu::weak]] void NMI_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void SVC_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void DebugMon_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void PendSV_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void SysTick_Handler() { Default_Handler(); }
extern "C" [[gnu::weak]] void CAN1_TX_IRQHandler() { Default_Handler(); }
extern "C" [[gnu::weak]] void CAN1_RX0_IRQHandler() { Default_Handler(); }
extern "C" [[gnu::weak]] void CAN1_RX1_IRQHandler() { Default_Handler(); }
extern "C" [[gnu::weak]] void CAN1_SCE_IRQHandler() { Default_Handler(); }
extern "C" [[gnu::weak]] void USART1_IRQHandler() { Default_Handler(); }
extern "C" [[gnu::weak]] void UART4_IRQHandler() { Default_Handler(); }
