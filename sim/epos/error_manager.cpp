// sim/epos/error_manager.cpp: EMCY payloads, error register and error history.
#include "sim/epos/error_manager.hpp"

namespace hip::sim::epos {

namespace od = canopen::od;

std::uint8_t register_bits_for(std::uint16_t code) noexcept {
  std::uint8_t bits = error_register::kGeneric;
  switch (code >> 12) {
    case 0x2:
      bits |= error_register::kCurrent;
      break;
    case 0x3:
      bits |= error_register::kVoltage;
      break;
    case 0x4:
      bits |= error_register::kTemperature;
      break;
    case 0x7:
      bits |= error_register::kMotion;
      break;  // sensors (encoder)
    case 0x8:
      bits |= (code >> 8) == 0x86 ? error_register::kMotion : error_register::kCommunication;
      break;
    default:
      break;
  }
  return bits;
}

std::uint8_t ErrorManager::error_register() const noexcept {
  return static_cast<std::uint8_t>(od_.get(od::kErrorRegister));
}

ErrorManager::Payload ErrorManager::raise(std::uint16_t code, bool device_fault) noexcept {
  for (int i = kHistoryDepth; i > 1; --i) {
    od_.set({od::kErrorHistory, static_cast<std::uint8_t>(i)},
            od_.get({od::kErrorHistory, static_cast<std::uint8_t>(i - 1)}));
  }
  od_.set({od::kErrorHistory, 1}, code);
  const std::int64_t count = od_.get({od::kErrorHistory, 0});
  if (count < kHistoryDepth) od_.set({od::kErrorHistory, 0}, count + 1);
  const std::uint8_t reg = static_cast<std::uint8_t>(error_register() | register_bits_for(code));
  od_.set(od::kErrorRegister, reg);
  if (device_fault) od_.set(od::kErrorCode, code);
  return {static_cast<std::uint8_t>(code & 0xFF),
          static_cast<std::uint8_t>(code >> 8),
          reg,
          0,
          0,
          0,
          0,
          0};
}

std::optional<ErrorManager::Payload> ErrorManager::reset() noexcept {
  const bool was_set = error_register() != 0 || od_.get(od::kErrorCode) != 0;
  od_.set(od::kErrorRegister, 0);
  od_.set(od::kErrorCode, 0);
  if (!was_set) return std::nullopt;
  return Payload{};
}

void ErrorManager::clear_history() noexcept {
  for (std::uint8_t i = 0; i <= kHistoryDepth; ++i) od_.set({od::kErrorHistory, i}, 0);
}

}  // namespace hip::sim::epos
