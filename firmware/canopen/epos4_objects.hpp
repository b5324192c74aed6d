// firmware/canopen/epos4_objects.hpp: the EPOS4 object dictionary entries this project uses
// (index, sub-index) and the EPOS4 EMCY error codes, shared by the master and the emulator.
// Source: maxon EPOS4 Firmware Specification and a maxon EPOS4 EDS (see docs in README);
// entries marked "unverified" were confirmed from only one source and are named constants so
// they can be changed in one place. The start-up configuration (drive_config.hpp) and `hipctl
// commission` use the identity, motor, sensor and store objects (docs/epos4-facts.md sections 6,
// 10).
#pragma once

#include <cstdint>
#include <string_view>

namespace hip::canopen {

struct ObjectAddress {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  friend constexpr bool operator==(ObjectAddress, ObjectAddress) = default;
};

namespace od {
inline constexpr ObjectAddress kDeviceType{0x1000, 0};
inline constexpr ObjectAddress kErrorRegister{0x1001, 0};
inline constexpr std::uint16_t kErrorHistory = 0x1003;  // :00 count (write 0 clears), :01..05
inline constexpr ObjectAddress kCobIdSync{0x1005, 0};
inline constexpr ObjectAddress kCobIdEmcy{0x1014, 0};
inline constexpr std::uint16_t kConsumerHeartbeat = 0x1016;    // :01..02 node<<16 | ms
inline constexpr ObjectAddress kProducerHeartbeat{0x1017, 0};  // ms
inline constexpr std::uint16_t kIdentity = 0x1018;
inline constexpr ObjectAddress kVendorId{0x1018, 1};
inline constexpr ObjectAddress kProductCode{0x1018, 2};
inline constexpr ObjectAddress kRevisionNumber{0x1018, 3};
inline constexpr ObjectAddress kStoreParameters{0x1010, 1};  // "save" signature: all parameters
inline constexpr ObjectAddress kRestoreDefaults{0x1011, 1};  // "load" signature: factory values
inline constexpr std::uint16_t kRpdoCommBase = 0x1400;       // 1400..1403: :01 COB-ID, :02 type
inline constexpr std::uint16_t kRpdoMapBase = 0x1600;        // 1600..1603
inline constexpr std::uint16_t kTpdoCommBase =
    0x1800;  // 1800..1803: :01 COB-ID, :02 type, :03 inhibit
inline constexpr std::uint16_t kTpdoMapBase = 0x1A00;  // 1A00..1A03
inline constexpr ObjectAddress kNodeId{0x2000, 0};
inline constexpr ObjectAddress kCanBitRate{0x2001, 0};
inline constexpr ObjectAddress kSensorsConfiguration{
    0x3000, 1};  // bits 0-7 sensor 1, 8-15 sensor 2, 16-23 sensor 3
inline constexpr ObjectAddress kAxisConfigurationMisc{
    0x3000, 4};  // bit 0: axis polarity (direction) inverted
inline constexpr std::uint16_t kMotorData = 0x3001;
inline constexpr ObjectAddress kNominalCurrent{0x3001, 1};      // mA
inline constexpr ObjectAddress kOutputCurrentLimit{0x3001, 2};  // mA
inline constexpr ObjectAddress kPolePairs{0x3001, 3};
inline constexpr ObjectAddress kThermalTimeConstant{0x3001, 4};  // 0.1 s
inline constexpr ObjectAddress kTorqueConstant{0x3001, 5};       // uNm/A
inline constexpr ObjectAddress kMotorResistance{0x3002, 1};      // mOhm
inline constexpr ObjectAddress kMotorInductance{0x3002, 2};      // uH
inline constexpr ObjectAddress kGearNumerator{0x3003, 1};
inline constexpr ObjectAddress kGearDenominator{0x3003, 2};
inline constexpr ObjectAddress kGearMaxInputSpeed{0x3003, 3};  // rpm
inline constexpr ObjectAddress kEncoderPulses{0x3010, 1};      // pulses per turn (x 4 = counts)
inline constexpr ObjectAddress kEncoderType{0x3010, 2};        // bit 0: index channel (unverified)
inline constexpr ObjectAddress kCurrentPGain{0x30A0, 1};       // uV/A
inline constexpr ObjectAddress kCurrentIGain{0x30A0, 2};       // uV/(A ms)
inline constexpr ObjectAddress kCurrentActualAveraged{0x30D1, 1};  // mA (unit unverified)
inline constexpr ObjectAddress kCurrentActual{0x30D1, 2};          // mA (unit unverified)
inline constexpr ObjectAddress kErrorCode{0x603F, 0};
inline constexpr ObjectAddress kControlword{0x6040, 0};
inline constexpr ObjectAddress kStatusword{0x6041, 0};
inline constexpr ObjectAddress kQuickStopOption{0x605A, 0};
inline constexpr ObjectAddress kShutdownOption{0x605B, 0};
inline constexpr ObjectAddress kDisableOperationOption{0x605C, 0};
inline constexpr ObjectAddress kFaultReactionOption{0x605E, 0};
inline constexpr ObjectAddress kAbortConnectionOption{0x6007, 0};
inline constexpr ObjectAddress kModesOfOperation{0x6060, 0};
inline constexpr ObjectAddress kModesOfOperationDisplay{0x6061, 0};
inline constexpr ObjectAddress kPositionDemand{0x6062, 0};         // counts (PP, CSP)
inline constexpr ObjectAddress kPositionActual{0x6064, 0};         // counts
inline constexpr ObjectAddress kFollowingErrorWindow{0x6065, 0};   // counts
inline constexpr ObjectAddress kPositionWindow{0x6067, 0};         // counts (PP target reached)
inline constexpr ObjectAddress kPositionWindowTime{0x6068, 0};     // ms
inline constexpr ObjectAddress kVelocityDemand{0x606B, 0};         // rpm
inline constexpr ObjectAddress kVelocityActual{0x606C, 0};         // rpm
inline constexpr ObjectAddress kVelocityWindow{0x606D, 0};         // rpm (PV target reached)
inline constexpr ObjectAddress kVelocityWindowTime{0x606E, 0};     // ms
inline constexpr ObjectAddress kTargetTorque{0x6071, 0};           // per mille of 6076
inline constexpr ObjectAddress kMotorRatedTorque{0x6076, 0};       // uNm
inline constexpr ObjectAddress kTorqueActual{0x6077, 0};           // per mille of 6076
inline constexpr ObjectAddress kTargetPosition{0x607A, 0};         // counts
inline constexpr ObjectAddress kMaxProfileVelocity{0x607F, 0};     // rpm
inline constexpr ObjectAddress kMaxMotorSpeed{0x6080, 0};          // rpm
inline constexpr ObjectAddress kProfileVelocity{0x6081, 0};        // rpm (PP)
inline constexpr ObjectAddress kProfileAcceleration{0x6083, 0};    // rpm/s (PP, PV)
inline constexpr ObjectAddress kQuickStopDeceleration{0x6085, 0};  // rpm/s
inline constexpr ObjectAddress kProfileDeceleration{0x6084, 0};    // rpm/s (PP, PV, slow-down ramp)
inline constexpr ObjectAddress kMotionProfileType{0x6086, 0};      // 0 linear ramps (trapezoidal)
inline constexpr ObjectAddress kVelocityOffset{0x60B1, 0};         // rpm
inline constexpr ObjectAddress kTorqueOffset{0x60B2, 0};           // per mille
inline constexpr ObjectAddress kInterpolationPeriodValue{0x60C2, 1};
inline constexpr ObjectAddress kInterpolationPeriodIndex{0x60C2, 2};  // 10^index s
inline constexpr ObjectAddress kFollowingErrorActual{0x60F4, 0};      // counts
inline constexpr ObjectAddress kTargetVelocity{0x60FF, 0};            // rpm
// Homing mode (CiA 402-2 section 9, EPOS4 firmware specification "Homing mode").
inline constexpr ObjectAddress kHomeOffset{
    0x607C,
    0};  // counts, moved from the reference (unverified: EPOS4 names it home offset move distance)
inline constexpr ObjectAddress kHomingMethod{0x6098, 0};       // I8
inline constexpr ObjectAddress kHomingSwitchSpeed{0x6099, 1};  // rpm, speed for switch search
inline constexpr ObjectAddress kHomingZeroSpeed{0x6099, 2};    // rpm, speed for zero (index) search
inline constexpr ObjectAddress kHomingAcceleration{0x609A, 0};      // rpm/s
inline constexpr ObjectAddress kHomePosition{0x30B1, 0};            // counts given to the reference
inline constexpr ObjectAddress kHomingCurrentThreshold{0x30B2, 0};  // mA, methods -1..-4
inline constexpr ObjectAddress kMotorType{0x6402, 0};
inline constexpr ObjectAddress kSupportedDriveModes{0x6502, 0};  // CiA 402 bit field
}  // namespace od

// Values the configuration writes or checks (docs/epos4-facts.md section 10).
inline constexpr std::uint32_t kDeviceTypeCia402Servo = 0x00020192;  // profile 402, servo drive
inline constexpr std::uint32_t kMaxonVendorId = 0x000000FB;
inline constexpr std::uint32_t kEpos4ProductCode = 0x65000000;  // unverified: one EDS only
inline constexpr std::uint16_t kMotorTypeBrushedDc = 1;         // 6402: phase modulated DC motor
inline constexpr std::uint16_t kMotorTypeSinusoidalBldc = 10;
inline constexpr std::uint16_t kMotorTypeTrapezoidalBldc = 11;
inline constexpr std::uint32_t kSensorDigitalEncoder1 = 0x01;  // 3000:01 bits 0-7
inline constexpr std::uint32_t kSensorDigitalHall = 0x10;      // 3000:01 bits 16-23 (EC motors)
inline constexpr std::uint32_t kAxisPolarityInverted = 0x1;    // 3000:04 bit 0
inline constexpr std::uint16_t kEncoderTypeWithIndex = 0x1;    // 3010:02 (unverified)
// CiA 301 7.5.2.13-14: the signatures written to 1010:xx / 1011:xx, ASCII little-endian.
inline constexpr std::uint32_t kSaveSignature = 0x65766173;  // "save"
inline constexpr std::uint32_t kLoadSignature = 0x64616F6C;  // "load"

// PDO mapping entry (16xx/1Axx:01..08): index << 16 | sub << 8 | length in bits.
constexpr std::uint32_t pdo_map_entry(ObjectAddress a, std::uint8_t bits) {
  return (std::uint32_t{a.index} << 16) | (std::uint32_t{a.sub} << 8) | bits;
}

// EPOS4 EMCY error codes (first two bytes of an EMCY frame).
enum class EmcyCode : std::uint16_t {
  kNoError = 0x0000,  // error reset / no error
  kGeneric = 0x1000,
  kOvercurrent = 0x2310,
  kPowerStageProtection = 0x2320,
  kOvervoltage = 0x3210,
  kUndervoltage = 0x3220,
  kThermalOverload = 0x4210,
  kMotorThermalOverload = 0x4380,
  kLogicSupplyLow = 0x5113,
  kCanOverrun = 0x8110,
  kCanOverrunRx = 0x8111,
  kCanErrorPassive = 0x8120,
  kHeartbeatError = 0x8130,
  kPdoCobIdCollision = 0x8150,
  kCanBusOff = 0x81FD,
  kCanRxQueueOverflow = 0x81FE,
  kCanTxQueueOverflow = 0x81FF,
  kPdoLengthError = 0x8210,
  kPdoLengthExceeded = 0x8220,
  kUnexpectedSyncLength = 0x8240,
  kRpdoTimeout = 0x8250,
  kFollowingError = 0x8611,
  kEncoderError =
      0x7320,  // CiA 402 "position sensor" class; EPOS4 uses 0x7320-range codes (unverified)
  kParameterError = 0x6320,  // CiA 301 "software: parameter error" (EPOS4 use unverified)
  kSto = 0x8A88,
  kWatchdog = 0xFF02,
};

constexpr std::string_view emcy_name(std::uint16_t code) noexcept {
  switch (static_cast<EmcyCode>(code)) {
    case EmcyCode::kNoError:
      return "no error";
    case EmcyCode::kGeneric:
      return "generic error";
    case EmcyCode::kOvercurrent:
      return "overcurrent";
    case EmcyCode::kPowerStageProtection:
      return "power stage protection";
    case EmcyCode::kOvervoltage:
      return "overvoltage";
    case EmcyCode::kUndervoltage:
      return "undervoltage";
    case EmcyCode::kThermalOverload:
      return "thermal overload";
    case EmcyCode::kMotorThermalOverload:
      return "motor thermal overload";
    case EmcyCode::kLogicSupplyLow:
      return "logic supply voltage too low";
    case EmcyCode::kCanOverrun:
      return "CAN overrun (objects lost)";
    case EmcyCode::kCanOverrunRx:
      return "CAN overrun (rx)";
    case EmcyCode::kCanErrorPassive:
      return "CAN error passive";
    case EmcyCode::kHeartbeatError:
      return "heartbeat error";
    case EmcyCode::kPdoCobIdCollision:
      return "PDO COB-ID collision";
    case EmcyCode::kCanBusOff:
      return "CAN bus off";
    case EmcyCode::kCanRxQueueOverflow:
      return "CAN rx queue overflow";
    case EmcyCode::kCanTxQueueOverflow:
      return "CAN tx queue overflow";
    case EmcyCode::kPdoLengthError:
      return "PDO length error";
    case EmcyCode::kPdoLengthExceeded:
      return "PDO length exceeded";
    case EmcyCode::kUnexpectedSyncLength:
      return "unexpected SYNC length";
    case EmcyCode::kRpdoTimeout:
      return "RPDO timeout";
    case EmcyCode::kFollowingError:
      return "following error";
    case EmcyCode::kEncoderError:
      return "encoder error";
    case EmcyCode::kParameterError:
      return "parameter error";
    case EmcyCode::kSto:
      return "STO active";
    case EmcyCode::kWatchdog:
      return "watchdog error";
  }
  return "unknown EMCY code";
}

}  // namespace hip::canopen
