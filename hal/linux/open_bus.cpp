// hal/linux/open_bus.cpp: the bus-string factory on Linux (grammar in hal/open_bus.hpp).
#include "hal/open_bus.hpp"

#include <charconv>
#include <string>

#include "hal/linux/socketcan_bus.hpp"
#include "hal/linux/udp_bus.hpp"
#include "hal/virtual/virtual_registry.hpp"

namespace hip::hal {

namespace {
constexpr std::string_view kGrammar = "expected socketcan:IF, udp:GROUP:PORT or virtual:NAME";

OpenBusResult bad(std::string_view spec, std::string_view why) {
  return OpenBusResult::fail("bus '" + std::string(spec) + "': " + std::string(why));
}
}  // namespace

OpenBusResult open_bus(std::string_view spec) {
  const auto colon = spec.find(':');
  const std::string_view kind = spec.substr(0, colon);
  const std::string_view rest =
      colon == std::string_view::npos ? std::string_view() : spec.substr(colon + 1);
  if (kind == "socketcan") {
    if (rest.empty()) return bad(spec, "missing the interface name (socketcan:vcan0)");
    return open_socketcan(rest);
  }
  if (kind == "udp") {
    if (colon == std::string_view::npos) return open_udp_bus();
    const auto c2 = rest.rfind(':');
    if (c2 == std::string_view::npos || c2 == 0 || c2 + 1 == rest.size()) {
      return bad(spec, "expected udp:GROUP:PORT, e.g. udp:239.74.163.2:43113");
    }
    const std::string_view port_text = rest.substr(c2 + 1);
    unsigned port = 0;
    const auto [end, ec] =
        std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
    if (ec != std::errc() || end != port_text.data() + port_text.size() || port == 0 ||
        port > 65535) {
      return bad(spec, "port '" + std::string(port_text) + "' is not a number in 1..65535");
    }
    return open_udp_bus(rest.substr(0, c2), static_cast<std::uint16_t>(port));
  }
  if (kind == "virtual") {
    if (rest.empty()) return bad(spec, "missing the bus name (virtual:NAME)");
    return open_virtual_bus_realtime(spec);
  }
  if (spec.empty()) return OpenBusResult::fail("empty bus string: " + std::string(kGrammar));
  return bad(spec, "unknown bus kind '" + std::string(kind) + "': " + std::string(kGrammar));
}

std::string_view log_channel_name(std::string_view spec) noexcept {
  if (spec.starts_with("socketcan:")) return spec.substr(10);
  if (spec.starts_with("virtual:")) return spec.substr(8);
  if (spec.starts_with("udp")) return "udp";
  return spec;
}

}  // namespace hip::hal
