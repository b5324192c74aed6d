// host_tools/hipctl/sdo_session.cpp: see sdo_session.hpp.
#include "host_tools/hipctl/sdo_session.hpp"

#include <fmt/core.h>

#include <algorithm>

#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/parse.hpp"

namespace hip::tools {

SdoSession::SdoSession(hal::CanBus& bus, canopen::NodeId node, double timeout_s)
    : bus_(bus),
      node_(node),
      timeout_s_(timeout_s),
      client_(bus, node, static_cast<hal::Nanos>(timeout_s * 1e9)) {}

SdoOutcome SdoSession::read(canopen::ObjectAddress obj) {
  const hal::Nanos now = hal::monotonic_clock().now();
  client_.upload(obj, now);  // a refused start leaves the client failed: wait() reports it
  return wait(obj);
}

SdoOutcome SdoSession::write(canopen::ObjectAddress obj, const std::vector<std::uint8_t>& data) {
  const hal::Nanos now = hal::monotonic_clock().now();
  client_.download(obj, data, now);
  return wait(obj);
}

SdoOutcome SdoSession::wait(canopen::ObjectAddress obj) {
  const hal::Clock& clock = hal::monotonic_clock();
  while (client_.busy()) {
    const hal::Nanos now = clock.now();
    hal::CanFrame f;
    const hal::RecvResult r = bus_.receive(f, now + 5'000'000);
    const hal::Nanos after = clock.now();
    if (r.status == hal::RecvStatus::kFrame) client_.process(f, after);
    if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      return {false, {}, fmt::format("bus '{}': receive failed", bus_.name())};
    }
    client_.poll(after);
  }
  SdoOutcome out;
  if (client_.state() == canopen::SdoState::kDone) {
    out.ok = true;
    const auto d = client_.data();
    out.data.assign(d.begin(), d.end());
    return out;
  }
  const canopen::SdoResult& res = client_.result();
  const std::string where = fmt::format("node {} object {}", node_, format_object_address(obj));
  if (res.error == canopen::SdoError::kServerAbort) {
    out.error = fmt::format("{}: {} (abort 0x{:08X})", where, canopen::sdo_abort_name(res.abort),
                            static_cast<std::uint32_t>(res.abort));
  } else if (res.error == canopen::SdoError::kTimeout) {
    out.error = fmt::format("{}: no SDO answer from node {} on {} within {} s", where, node_,
                            bus_.name(), timeout_s_);
  } else {
    out.error = fmt::format("{}: {}", where, canopen::sdo_error_name(res.error));
  }
  return out;
}

canopen::ObjectAddress parse_object_address(const std::string& text) {
  std::string idx = text;
  std::string sub = "0";
  if (const auto colon = text.find(':'); colon != std::string::npos) {
    idx = text.substr(0, colon);
    sub = text.substr(colon + 1);
  }
  if (idx.size() > 2 && idx[0] == '0' && (idx[1] == 'x' || idx[1] == 'X')) idx = idx.substr(2);
  if (sub.size() > 2 && sub[0] == '0' && (sub[1] == 'x' || sub[1] == 'X')) sub = sub.substr(2);
  long i = 0;
  long s = 0;
  try {
    i = parse_integer("index", idx, 16);
    s = parse_integer("sub-index", sub, 16);
  } catch (const BadInput&) {
    throw BadInput(
        fmt::format("object '{}': expected INDEX[:SUB] in hex, e.g. 6060 or 1A00:01", text));
  }
  if (i < 0 || i > 0xFFFF || s < 0 || s > 0xFF) {
    throw BadInput(fmt::format("object '{}': index must be 0..FFFF and sub-index 0..FF", text));
  }
  return {static_cast<std::uint16_t>(i), static_cast<std::uint8_t>(s)};
}

std::string format_object_address(canopen::ObjectAddress a) {
  return fmt::format("0x{:04X}:{:02X}", a.index, a.sub);
}

}  // namespace hip::tools
