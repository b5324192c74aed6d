// hal/open_result.hpp: the result of opening a bus by its string. A value, not an exception:
// the firmware's Linux port opens its bus with it too. Host tools turn a failure into BadInput.
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "hal/can.hpp"

namespace hip::hal {

struct OpenBusResult {
  std::unique_ptr<CanBus> bus;  // null on failure
  std::string error;            // one line naming the problem, empty on success

  explicit operator bool() const noexcept { return bus != nullptr; }

  static OpenBusResult ok(std::unique_ptr<CanBus> b) { return {std::move(b), {}}; }
  static OpenBusResult fail(std::string why) { return {nullptr, std::move(why)}; }
};

}  // namespace hip::hal
