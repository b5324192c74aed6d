// sim/epos/error_manager.hpp: the drive's error bookkeeping (CiA 301 7.2.7 EMCY, 7.5.2.2 error
// register 1001, 7.5.2.4 pre-defined error field 1003) and 603F error code (CiA 402). It builds
// the EMCY payloads; the drive decides whether the NMT state lets them onto the bus.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {

// Error register (1001) bits, CiA 301 table 48.
namespace error_register {
inline constexpr std::uint8_t kGeneric = 1u << 0;
inline constexpr std::uint8_t kCurrent = 1u << 1;
inline constexpr std::uint8_t kVoltage = 1u << 2;
inline constexpr std::uint8_t kTemperature = 1u << 3;
inline constexpr std::uint8_t kCommunication = 1u << 4;
inline constexpr std::uint8_t kDeviceProfile = 1u << 5;
// EPOS4 uses bit 7 (manufacturer specific) for motion errors such as the following error and
// sensor errors (unverified: maxon firmware specification only).
inline constexpr std::uint8_t kMotion = 1u << 7;
}  // namespace error_register

// Register bits that an EMCY code sets (by its CiA 301 error code class).
std::uint8_t register_bits_for(std::uint16_t code) noexcept;

class ErrorManager {
 public:
  using Payload = std::array<std::uint8_t, 8>;
  static constexpr int kHistoryDepth = 5;  // 1003:01..05

  explicit ErrorManager(ObjectDictionary& od) : od_(od) {}

  // Records an error: history (newest at 1003:01), 1001 bits, 603F for device faults. Returns the
  // EMCY payload: code (LE), error register, five manufacturer bytes (0).
  Payload raise(std::uint16_t code, bool device_fault) noexcept;
  // Clears 1001 and 603F. Returns the "error reset" EMCY (code 0) when anything was set.
  std::optional<Payload> reset() noexcept;
  // 1003:00 written with 0.
  void clear_history() noexcept;

  std::uint8_t error_register() const noexcept;

 private:
  ObjectDictionary& od_;
};

}  // namespace hip::sim::epos
