// tests/mcu/fake_chip.cpp: the simulated register file (fake_chip.hpp). Interrupts run only at
// WFI: the ones pended in the NVIC, a UART's TXE interrupt while enabled and TXE is set, then the
// SysTick.
#include "tests/mcu/fake_chip.hpp"

#include "firmware/port/stm32f405/registers.hpp"

extern "C" {
void SysTick_Handler();
void CAN1_TX_IRQHandler();
void USART1_IRQHandler();
void UART4_IRQHandler();
}

namespace hip::test {
namespace {

FakeChip* g_chip = nullptr;

constexpr std::uintptr_t kUsarts[] = {0x40011000u, 0x40004C00u};
constexpr std::uint32_t kSentinel = 0xDEADBEEFu;

FakeChip* new_chip() {
  auto* c = new FakeChip;
  c->regs[port::flash::kCr] = port::flash::kCrLock;  // the reset value: locked
  return c;
}

// The flash interface at an access of one of its registers (see fake_chip.hpp).
void flash_access(FakeChip& c, std::uintptr_t address, std::uint32_t& r) {
  using namespace port::flash;
  if (address == kKeyr) {
    c.flash_key1_seen = r == kKey1;  // the previous write; this access precedes the next one
  } else if (address == kCr) {
    if (c.flash_key1_seen && c.regs[kKeyr] == kKey2 && !c.flash_keys_ignored) r &= ~kCrLock;
    c.flash_key1_seen = false;
  } else if (address == kSr) {
    std::uint32_t& cr = c.regs[kCr];
    r = 0;
    if ((cr & kCrStrt) != 0) {
      if (c.flash_busy_left < 0) c.flash_busy_left = c.flash_busy_polls;
      if (c.flash_busy_left > 0) {
        --c.flash_busy_left;
        r = kSrBsy;
        return;
      }
      c.flash_busy_left = -1;
      cr &= ~kCrStrt;
      if ((cr & kCrLock) == 0 && (cr & kCrSer) != 0 && c.flash_error == 0) {
        const std::uint32_t snb = (cr >> kCrSnbShift) & 0xFu;
        c.flash_erased.push_back(snb);
        c.flash_erase_psize.push_back(cr & (3u << kCrPsizeShift));
        const std::uintptr_t base = 0x08020000u + (snb - 5) * 0x20000u;  // sectors 5-11: 128 KB
        for (std::uintptr_t a = base; a < base + 0x20000u; a += 4) c.regs[a] = 0xFFFFFFFFu;
      }
    }
    r |= c.flash_error;
  }
}

}  // namespace

FakeChip& chip() {
  if (!g_chip) g_chip = new_chip();
  return *g_chip;
}

void reset_chip() {
  delete g_chip;
  g_chip = new_chip();
}

std::pair<std::uintptr_t, std::uint32_t> FakeChip::hottest() const {
  std::pair<std::uintptr_t, std::uint32_t> best{0, 0};
  for (const auto& [a, n] : accesses) {
    if (n > best.second) best = {a, n};
  }
  return best;
}

const std::string& FakeChip::output() {
  if (uart_dr != 0 && regs[uart_dr] != kSentinel) {
    uart_out.push_back(static_cast<char>(regs[uart_dr]));
    regs[uart_dr] = kSentinel;
  }
  return uart_out;
}

}  // namespace hip::test

namespace hip::port {

volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  using test::chip;
  test::FakeChip& c = chip();
  ++c.accesses[address];
  std::uint32_t& r = c.regs[address];
  for (std::uintptr_t u : test::kUsarts) {
    if (address == u + usart::kSr) r = c.txe ? usart::kSrTxe : 0;
    if (address == u + usart::kDr) {
      // The previous write, if any, is collected before the next access can overwrite it.
      if (c.uart_dr == address && r != test::kSentinel) c.uart_out.push_back(static_cast<char>(r));
      c.uart_dr = address;
      r = test::kSentinel;
    }
  }
  if (address == can::kCan1 + can::kMsr) {
    const bool inrq = (c.regs[can::kCan1 + can::kMcr] & can::kMcrInrq) != 0;
    r = (r & ~can::kMsrInak) | (inrq ? can::kMsrInak : 0);
  }
  if (address == can::kCan1 + can::kTsr) {
    r = c.can_mailboxes_free ? (can::kTsrTme0 | can::kTsrTme0 << 1 | can::kTsrTme0 << 2) : 0;
  }
  if (address == iwdg::kSr) r = iwdg::kSrPvu | iwdg::kSrRvu;  // never clear
  if (address >= flash::kAcr && address <= flash::kCr) test::flash_access(c, address, r);
  if (address == core::kSysTickCvr) r = c.regs[core::kSysTickRvr];  // the start of a period
  return *reinterpret_cast<volatile std::uint32_t*>(&r);
}

void wait_for_interrupt() noexcept {
  test::FakeChip& c = test::chip();
  for (unsigned word = 0; word < 3; ++word) {
    std::uint32_t& pending = c.regs[core::kNvicIspr + 4u * word];
    const std::uint32_t now = pending;
    pending = 0;
    for (unsigned bit = 0; bit < 32; ++bit) {
      if ((now & (1u << bit)) == 0) continue;
      const unsigned irq = 32 * word + bit;
      if (irq == irq::kCan1Tx) CAN1_TX_IRQHandler();
      if (irq == irq::kUsart1) USART1_IRQHandler();
      if (irq == irq::kUart4) UART4_IRQHandler();
    }
  }
  // A UART's TXE interrupt is a level: it fires while TXEIE is set and TXE is.
  if (c.txe && (c.regs[0x40011000u + usart::kCr1] & usart::kCr1Txeie)) USART1_IRQHandler();
  if (c.txe && (c.regs[0x40004C00u + usart::kCr1] & usart::kCr1Txeie)) UART4_IRQHandler();
  SysTick_Handler();
}

// The image's startup.cpp measures the painted stack; the host has none.
std::uint32_t stack_high_water_bytes() noexcept { return 0; }
void repaint_stack() noexcept {}

}  // namespace hip::port
