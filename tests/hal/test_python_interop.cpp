// tests/hal/test_python_interop.cpp: our software bus against python-can 4.1's udp_multicast
// (Debian python3-can) as a separate process: our datagram is byte-identical to python-can's
// pack_message() for the same frame, and frames go both ways unchanged, with standard and
// extended ids, remote frames and every DLC 0..8. Runs in its own network namespace
// (run_in_netns.sh); label `python`.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "hal/can_text.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/python_can_codec.hpp"
#include "hal/open_bus.hpp"

namespace hip::hal {
namespace {

constexpr const char* kBus = "udp:239.74.163.2:43123";

// Every shape the interop must cover: std/ext ids, data frames with DLC 0..8, remote frames.
std::vector<CanFrame> all_shapes() {
  std::vector<CanFrame> v;
  for (bool ext : {false, true}) {
    for (std::uint8_t len = 0; len <= 8; ++len) {
      CanFrame f;
      f.extended = ext;
      f.id = ext ? 0x1F334450u + 2u * len : 0x120u + 2u * len;  // even: see the echo peer
      f.len = len;
      for (std::uint8_t i = 0; i < len; ++i)
        f.data[i] = static_cast<std::uint8_t>(0xF0 - 17 * i + len);
      v.push_back(f);
    }
    for (std::uint8_t dlc : {0, 3, 8}) {
      CanFrame r;
      r.extended = ext;
      r.rtr = true;
      r.id = 0x700u + 2u * dlc;
      r.len = dlc;
      v.push_back(r);
    }
  }
  return v;
}

// What python_can_peer.py prints for a received frame: "ID EXT RTR DLC DATAHEX".
std::string describe(const CanFrame& f) {
  char head[40];
  std::snprintf(head, sizeof head, "%X %d %d %d ", f.id, f.extended ? 1 : 0, f.rtr ? 1 : 0, f.len);
  std::string s = head;
  if (f.rtr || f.len == 0) return s + "-";
  for (std::uint8_t i = 0; i < f.len; ++i) {
    char b[3];
    std::snprintf(b, sizeof b, "%02X", f.data[i]);
    s += b;
  }
  return s;
}

class Peer {
 public:
  explicit Peer(const std::string& args) {
    const std::string cmd = std::string(HIP_PYTHON) + " " + HIP_PEER_SCRIPT + " " + args;
    pipe_ = popen(cmd.c_str(), "r");
  }
  ~Peer() {
    if (pipe_) pclose(pipe_);
  }
  std::string line() {
    char buf[4096];
    if (!pipe_ || !fgets(buf, sizeof buf, pipe_)) return "<eof>";
    std::string s = buf;
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
  }
  int close() {
    const int rc = pclose(pipe_);
    pipe_ = nullptr;
    return rc;
  }

 private:
  FILE* pipe_ = nullptr;
};

TEST(HalPythonInterop, DatagramIsByteIdenticalToPythonCan) {
  std::string args = "pack";
  const auto frames = all_shapes();
  for (const auto& f : frames) args.append(" ").append(format_cansend(f));
  Peer py(args);
  for (const auto& f : frames) {
    std::array<std::uint8_t, kPythonCanMaxDatagram> buf;
    const std::size_t n = encode_python_can(f, 1700000000.25, buf);
    ASSERT_GT(n, 0u);
    std::string hex;
    for (std::size_t i = 0; i < n; ++i) {
      char b[3];
      std::snprintf(b, sizeof b, "%02x", buf[i]);
      hex += b;
    }
    EXPECT_EQ(py.line(), hex) << format_cansend(f);
    // and our decoder reads python-can's bytes back to the same frame
    PythonCanMessage m;
    ASSERT_EQ(decode_python_can(std::span<const std::uint8_t>(buf.data(), n), m),
              DecodeStatus::kOk);
    EXPECT_EQ(describe(m.frame), describe(f));
    EXPECT_DOUBLE_EQ(m.timestamp, 1700000000.25);
  }
  EXPECT_EQ(py.close(), 0);
}

TEST(HalPythonInterop, CppToPythonCan) {
  auto bus = open_bus(kBus);
  ASSERT_TRUE(bus) << bus.error;
  const auto frames = all_shapes();
  Peer py(std::string("recv 239.74.163.2 43123 ").append(std::to_string(frames.size())));
  ASSERT_EQ(py.line(), "ready");
  for (const auto& f : frames) {
    ASSERT_EQ(bus.bus->send(f), SendStatus::kOk);
    EXPECT_EQ(py.line(), describe(f));
  }
  EXPECT_EQ(py.close(), 0);
}

TEST(HalPythonInterop, PythonCanToCpp) {
  auto bus = open_bus(kBus);
  ASSERT_TRUE(bus) << bus.error;
  const auto frames = all_shapes();
  std::string args = "send 239.74.163.2 43123";
  for (const auto& f : frames) args.append(" ").append(format_cansend(f));
  Peer py(args);
  ASSERT_EQ(py.line(), "ready");
  for (const auto& want : frames) {
    CanFrame got;
    const RecvResult r = bus.bus->receive(got, monotonic_clock().now() + 5'000'000'000);
    ASSERT_EQ(r.status, RecvStatus::kFrame) << "waiting for " << format_cansend(want);
    EXPECT_EQ(describe(got), describe(want));
    EXPECT_EQ(got.data, want.data);  // bytes beyond len are zero on both sides
  }
  EXPECT_EQ(py.close(), 0);
}

TEST(HalPythonInterop, PythonCanEchoesOurFrames) {
  auto bus = open_bus(kBus);
  ASSERT_TRUE(bus) << bus.error;
  const auto frames = all_shapes();
  Peer py(std::string("echo 239.74.163.2 43123 ").append(std::to_string(frames.size())));
  ASSERT_EQ(py.line(), "ready");
  for (const auto& f : frames) {
    ASSERT_EQ(bus.bus->send(f), SendStatus::kOk);
    CanFrame got;
    ASSERT_EQ(bus.bus->receive(got, monotonic_clock().now() + 5'000'000'000).status,
              RecvStatus::kFrame);
    CanFrame want = f;
    want.id += 1;
    EXPECT_EQ(describe(got), describe(want));
  }
  EXPECT_EQ(py.close(), 0);
}

}  // namespace
}  // namespace hip::hal
