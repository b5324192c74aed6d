// hal/virtual/virtual_registry.cpp: the process-wide table of named virtual buses and the
// endpoint handles that keep a bus alive (see the header for the two waiting modes).
#include "hal/virtual/virtual_registry.hpp"

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>

namespace hip::hal {

namespace {

class SteadyClock final : public Clock {
 public:
  Nanos now() const noexcept override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

struct SharedBus {
  SharedBus(const Clock& c, const VirtualBusConfig& cfg, std::string_view name, bool rt)
      : clock(&c), realtime(rt), bus(c, cfg, name) {}
  const Clock* clock;
  bool realtime;
  std::mutex mutex;  // used only in real-time mode
  std::condition_variable arrived;
  VirtualBus bus;
};

class Handle final : public CanBus {
 public:
  Handle(std::shared_ptr<SharedBus> shared, VirtualEndpoint* ep) : s_(std::move(shared)), ep_(ep) {}
  ~Handle() override {
    auto lock = guard();
    s_->bus.close_endpoint(*ep_);
  }

  SendStatus send(const CanFrame& frame) noexcept override {
    SendStatus st;
    {
      auto lock = guard();
      st = ep_->send(frame);
    }
    if (s_->realtime && st == SendStatus::kOk) s_->arrived.notify_all();
    return st;
  }

  RecvResult receive(CanFrame& out, Nanos deadline) noexcept override {
    if (!s_->realtime) return ep_->receive(out, deadline);
    std::unique_lock lock(s_->mutex);
    for (;;) {
      RecvResult r = ep_->receive(out, deadline);
      if (r.status != RecvStatus::kTimeout) return r;
      const Nanos now = s_->clock->now();
      if (now >= deadline) return r;
      const Nanos wake = std::min(deadline, ep_->next_arrival());
      s_->arrived.wait_until(lock,
                             std::chrono::steady_clock::time_point(std::chrono::nanoseconds(wake)));
    }
  }

  bool set_filters(std::span<const CanFilter> filters) noexcept override {
    auto lock = guard();
    return ep_->set_filters(filters);
  }
  BusState state() const noexcept override { return ep_->state(); }
  std::string_view name() const noexcept override { return ep_->name(); }

  VirtualBus& bus() noexcept { return s_->bus; }
  VirtualEndpoint& endpoint() noexcept { return *ep_; }

 private:
  std::unique_lock<std::mutex> guard() const {
    return s_->realtime ? std::unique_lock(s_->mutex) : std::unique_lock<std::mutex>();
  }
  std::shared_ptr<SharedBus> s_;
  VirtualEndpoint* ep_;
};

std::mutex g_registry_mutex;
std::map<std::string, std::weak_ptr<SharedBus>, std::less<>>& registry() {
  static std::map<std::string, std::weak_ptr<SharedBus>, std::less<>> r;
  return r;
}

OpenBusResult open_named(std::string_view name, const Clock& clock, const VirtualBusConfig& config,
                         bool realtime) {
  constexpr std::string_view kPrefix = "virtual:";
  if (name.starts_with(kPrefix)) name.remove_prefix(kPrefix.size());
  if (name.empty())
    return OpenBusResult::fail("bus 'virtual:': missing the bus name after 'virtual:'");
  const std::string full = std::string(kPrefix) + std::string(name);
  std::lock_guard lock(g_registry_mutex);
  auto& table = registry();
  std::shared_ptr<SharedBus> shared;
  if (auto it = table.find(name); it != table.end()) shared = it->second.lock();
  if (!shared) {
    if (config.max_endpoints == 0)
      return OpenBusResult::fail("bus '" + full + "': max_endpoints is 0");
    shared = std::make_shared<SharedBus>(clock, config, full, realtime);
    table[std::string(name)] = shared;
  } else if (shared->clock != &clock) {
    return OpenBusResult::fail("bus '" + full + "' is already open with another clock");
  }
  VirtualEndpoint* ep = nullptr;
  {
    std::unique_lock bus_lock =
        shared->realtime ? std::unique_lock(shared->mutex) : std::unique_lock<std::mutex>();
    ep = shared->bus.open_endpoint();
  }
  if (ep == nullptr) {
    return OpenBusResult::fail("bus '" + full + "': all " +
                               std::to_string(shared->bus.config().max_endpoints) +
                               " endpoints are in use");
  }
  return OpenBusResult::ok(std::make_unique<Handle>(std::move(shared), ep));
}

}  // namespace

const Clock& steady_clock() noexcept {
  static const SteadyClock clock;
  return clock;
}

OpenBusResult open_virtual_bus(std::string_view name, const Clock& clock,
                               const VirtualBusConfig& config) {
  return open_named(name, clock, config, false);
}

OpenBusResult open_virtual_bus_realtime(std::string_view name, const VirtualBusConfig& config) {
  return open_named(name, steady_clock(), config, true);
}

VirtualBus* virtual_bus_of(CanBus& bus) noexcept {
  auto* h = dynamic_cast<Handle*>(&bus);
  return h ? &h->bus() : nullptr;
}

VirtualEndpoint* virtual_endpoint_of(CanBus& bus) noexcept {
  if (auto* h = dynamic_cast<Handle*>(&bus)) return &h->endpoint();
  return dynamic_cast<VirtualEndpoint*>(&bus);
}

}  // namespace hip::hal
