// hal/virtual/virtual_registry.hpp: virtual buses found by name within one process, so that
// "virtual:NAME" means the same medium to every part of a program (firmware node, emulated
// drives, recorder) without passing a VirtualBus around. Host-side convenience around
// VirtualBus; the bus itself stays free of locks and of the OS.
//
// The first open of a name creates the bus with that call's clock and config; later opens join
// it (their clock must be the same object, their config is ignored). The bus lives while any
// endpoint of it is open.
//
// Two ways to wait:
// - lockstep (open_virtual_bus with a ManualClock or any Clock): receive() never waits, as in
//   VirtualBus.
// - real time (open_virtual_bus_realtime, what hal::open_bus("virtual:NAME") uses): the clock
//   is std::chrono::steady_clock (CLOCK_MONOTONIC on Linux, the same domain as the Linux
//   hal::MonotonicClock), calls are serialised by a mutex, and receive() sleeps on a condition
//   variable until a frame arrives or the deadline passes, so threads can share the bus.
#pragma once

#include <string_view>

#include "hal/clock.hpp"
#include "hal/open_result.hpp"
#include "hal/virtual/virtual_bus.hpp"

namespace hip::hal {

// `name` is "virtual:NAME" or just "NAME". Fails when all max_endpoints are in use or when the
// bus exists with a different clock.
OpenBusResult open_virtual_bus(std::string_view name, const Clock& clock,
                               const VirtualBusConfig& config = {});
OpenBusResult open_virtual_bus_realtime(std::string_view name, const VirtualBusConfig& config = {});

// The shared VirtualBus behind an open endpoint (for fault injection and counters), or nullptr
// if `bus` is not a registry endpoint.
VirtualBus* virtual_bus_of(CanBus& bus) noexcept;
VirtualEndpoint* virtual_endpoint_of(CanBus& bus) noexcept;

// The steady clock the real-time virtual buses use.
const Clock& steady_clock() noexcept;

}  // namespace hip::hal
