// tests/canopen/test_pdo_codec.cpp: mapping-driven PDO encode/decode, length checks and the
// rejection of mappings the master cannot interpret.
#include <gtest/gtest.h>

#include <array>

#include "firmware/canopen/pdo_codec.hpp"
#include "firmware/canopen/pdo_layout.hpp"

namespace hip::canopen {
namespace {

const PdoMapping kSwPos{{{{od::kStatusword, 16}, {od::kPositionActual, 32}}}, 2};

TEST(CanopenPdoCodec, DecodesLittleEndianInMappingOrder) {
  const std::array<std::uint8_t, 6> d{0x37, 0x16, 0xFE, 0xFF, 0xFF, 0xFF};
  TpdoValues v{};
  ASSERT_EQ(decode_tpdo(kSwPos, d, v), PdoStatus::kOk);
  EXPECT_EQ(v.statusword, 0x1637);
  EXPECT_EQ(v.position_actual, -2);
  EXPECT_EQ(v.present, TpdoValues::kStatusword | TpdoValues::kPositionActual);
}

TEST(CanopenPdoCodec, DecodesEveryTpdoObject) {
  const PdoMapping m{
      {{{od::kTorqueActual, 16}, {od::kModesOfOperationDisplay, 8}, {od::kVelocityActual, 32}}}, 3};
  const std::array<std::uint8_t, 7> d{0x18, 0xFC, 0x0A, 0x10, 0x27, 0x00, 0x00};
  TpdoValues v{};
  ASSERT_EQ(decode_tpdo(m, d, v), PdoStatus::kOk);
  EXPECT_EQ(v.torque_actual, -1000);
  EXPECT_EQ(v.mode_display, 10);
  EXPECT_EQ(v.velocity_actual, 10000);
  const PdoMapping f{{{{od::kFollowingErrorActual, 32}}}, 1};
  const std::array<std::uint8_t, 4> e{0x01, 0x00, 0x00, 0x80};
  ASSERT_EQ(decode_tpdo(f, e, v), PdoStatus::kOk);
  EXPECT_EQ(v.following_error, std::int32_t(0x80000001u));
  EXPECT_EQ(v.present, TpdoValues::kFollowingError);
}

TEST(CanopenPdoCodec, LengthErrorsLeaveTheValuesUntouched) {
  TpdoValues v{};
  v.statusword = 0x1234;
  v.position_actual = 99;
  const std::array<std::uint8_t, 8> d{1, 2, 3, 4, 5, 6, 7, 8};
  for (std::size_t n : {0u, 1u, 5u, 7u, 8u}) {
    EXPECT_EQ(decode_tpdo(kSwPos, std::span(d.data(), n), v), PdoStatus::kLengthMismatch) << n;
    EXPECT_EQ(v.statusword, 0x1234);
    EXPECT_EQ(v.position_actual, 99);
  }
}

TEST(CanopenPdoCodec, RejectsMappingsItCannotInterpret) {
  TpdoValues v{};
  const std::array<std::uint8_t, 8> d{};
  const PdoMapping unknown{{{{ObjectAddress{0x2000, 0}, 8}}}, 1};
  EXPECT_EQ(decode_tpdo(unknown, std::span(d.data(), 1), v), PdoStatus::kUnsupportedObject);
  const PdoMapping wrong_len{{{{od::kStatusword, 32}}}, 1};
  EXPECT_EQ(decode_tpdo(wrong_len, std::span(d.data(), 4), v), PdoStatus::kWrongObjectLength);
  const PdoMapping odd{{{{od::kStatusword, 12}}}, 1};
  EXPECT_EQ(validate_tpdo_mapping(odd), PdoStatus::kNotByteAligned);
  PdoMapping too_many{};
  too_many.count = 9;
  EXPECT_EQ(validate_tpdo_mapping(too_many), PdoStatus::kMappingTooLong);
  const PdoMapping too_long{
      {{{od::kPositionActual, 32}, {od::kVelocityActual, 32}, {od::kStatusword, 16}}}, 3};
  EXPECT_EQ(validate_tpdo_mapping(too_long), PdoStatus::kMappingTooLong);
  const PdoMapping twice{{{{od::kStatusword, 16}, {od::kStatusword, 16}}}, 2};
  EXPECT_EQ(validate_tpdo_mapping(twice), PdoStatus::kDuplicateObject);
  // RPDO objects are not TPDO objects and vice versa.
  EXPECT_EQ(validate_tpdo_mapping(PdoMapping{{{{od::kControlword, 16}}}, 1}),
            PdoStatus::kUnsupportedObject);
  EXPECT_EQ(validate_rpdo_mapping(PdoMapping{{{{od::kStatusword, 16}}}, 1}),
            PdoStatus::kUnsupportedObject);
}

TEST(CanopenPdoCodec, EncodesRpdoAndPadsWithZeros) {
  const PdoMapping m{{{{od::kControlword, 16}, {od::kTargetTorque, 16}}}, 2};
  RpdoValues v{};
  v.controlword = 0x000F;
  v.target_torque = -300;
  hal::CanFrame f{};
  f.data.fill(0xAA);
  ASSERT_EQ(encode_rpdo(m, v, f), PdoStatus::kOk);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(f.data[0], 0x0F);
  EXPECT_EQ(f.data[1], 0x00);
  EXPECT_EQ(f.data[2], 0xD4);
  EXPECT_EQ(f.data[3], 0xFE);
  EXPECT_EQ(f.data[4], 0);
  EXPECT_EQ(f.data[7], 0);
}

TEST(CanopenPdoCodec, EncodesEveryRpdoObject) {
  const PdoMapping m{
      {{{od::kTargetPosition, 32}, {od::kTorqueOffset, 16}, {od::kModesOfOperation, 8}}}, 3};
  RpdoValues v{};
  v.target_position = -2;
  v.torque_offset = 0x0102;
  v.modes_of_operation = -1;
  hal::CanFrame f{};
  ASSERT_EQ(encode_rpdo(m, v, f), PdoStatus::kOk);
  ASSERT_EQ(f.len, 7);
  const std::array<std::uint8_t, 7> want{0xFE, 0xFF, 0xFF, 0xFF, 0x02, 0x01, 0xFF};
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(f.data[i], want[i]) << i;
  const PdoMapping vel{{{{od::kTargetVelocity, 32}}}, 1};
  v.target_velocity = 1000;
  ASSERT_EQ(encode_rpdo(vel, v, f), PdoStatus::kOk);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(f.data[0], 0xE8);
  EXPECT_EQ(f.data[1], 0x03);
}

TEST(CanopenPdoCodec, LayoutsAreValid) {
  for (const PdoLayout* l : {&kMinimalCstLayout, &kTextbookCstLayout, &kTorqueActualCstLayout}) {
    for (std::size_t i = 0; i < l->rpdo_count; ++i)
      EXPECT_EQ(validate_rpdo_mapping(l->rpdo[i].mapping), PdoStatus::kOk);
    for (std::size_t i = 0; i < l->tpdo_count; ++i)
      EXPECT_EQ(validate_tpdo_mapping(l->tpdo[i].mapping), PdoStatus::kOk);
  }
  EXPECT_EQ(kMinimalCstLayout.rpdo[0].mapping.bytes(), 2);
  EXPECT_EQ(kMinimalCstLayout.tpdo[0].mapping.bytes(), 4);
}

}  // namespace
}  // namespace hip::canopen
