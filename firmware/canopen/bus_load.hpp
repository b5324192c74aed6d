// firmware/canopen/bus_load.hpp: the computed bus-load figures of a configuration, each with one
// definition and one name, used alike by hipctl busload, hip-firmware's start-up line and hip-sim:
//   cyclic worst case   SYNC + the synchronous PDOs of one period, every frame at its worst-case
//                       length with bit stuffing (55 + 10n bits), over the period's bit times;
//   with host traffic   the cyclic worst case plus the controller's host protocol frames of one
//                       period (host_frames 8-byte frames, 135 bits each: host_server.hpp sends
//                       at most one per period; while a torque probe runs one every
//                       kProbeHostFramePeriods periods, counted as that share per period);
//   (nominal: the same cyclic set at its unstuffed length, 47 + 8n bits.)
// The third figure, the measured worst cycle, is not computed here: the lockstep runner counts
// every frame on the medium per SYNC period (sim/runner/lockstep_runner.hpp).
// Frame lengths for CAN 2.0A (11-bit identifier, n data bytes, 3-bit interframe space included):
// nominal 47 + 8n bits; worst case with bit stuffing 55 + 10n bits (Davis, Burns, Bril, Lukkien,
// "Controller Area Network (CAN) schedulability analysis", Real-Time Systems 35(3), 2007, eq. 3:
// C = (g + 8n + 13 + floor((g + 8n - 1) / 4)) bit times with g = 34).
// The cyclic set per period: one SYNC (0 bytes) plus, per drive, every PDO whose transmission type
// is synchronous (1..240, a type-n PDO counting 1/n of its bits). Event-driven PDOs, heartbeats,
// EMCY and SDO are the headroom this figure leaves. With a torque probe (pdo_layout.hpp),
// `probed_drives` of the drives run probe_layout instead of layout, 20 bits more per period
// (585 bits with three drives); the host frame on top would make 720 bits, 72 %, over the 70 %
// budget, so the node sends it every other period then (controller_node.cpp): 652.5 bits per
// period on average, 65.25 % (a period with the host frame carries 720 bits, one without 585). The
// event traffic (heartbeats, EMCY, SDO) queues for the bus, so what it needs is that share free
// over time; the host frame still steps aside in a period with a heartbeat or an event-timer PDO
// (event_traffic.hpp), as without the probe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/canopen/pdo_layout.hpp"

namespace hip::canopen {

constexpr std::uint32_t frame_bits_nominal(std::uint32_t n) noexcept { return 47 + 8 * n; }
constexpr std::uint32_t frame_bits_worst(std::uint32_t n) noexcept { return 55 + 10 * n; }

struct BusLoadInput {
  std::uint32_t bitrate = 1'000'000;  // bit/s
  std::uint32_t period_us = 1000;     // SYNC period
  std::uint32_t drives = 3;
  PdoLayout layout = kMinimalCstLayout;
  std::uint32_t host_frames = 1;    // 8-byte host protocol frames per period
  std::uint32_t probed_drives = 0;  // of `drives`, those running probe_layout (torque probe)
  PdoLayout probe_layout = kTorqueActualCstLayout;
  std::uint32_t host_frame_periods = 1;  // one host frame slot every this many periods
};

// Periods per host frame while a torque probe runs (see the header).
inline constexpr std::uint32_t kProbeHostFramePeriods = 2;

struct BusLoad {
  double worst_bits = 0;  // cyclic worst case, per period (fractional for a type-n PDO)
  double nominal_bits = 0;
  double frames = 0;       // cyclic frames per period
  double period_bits = 0;  // bit times in one period
  double worst_pct = 0;    // cyclic worst case
  double nominal_pct = 0;
  double host_bits = 0;  // the host frames of one period (on average), worst case
  double with_host_bits = 0;
  double with_host_pct = 0;    // with host traffic
  double rpdo_worst_bits = 0;  // per drive (of those on `layout`)
  double tpdo_worst_bits = 0;  // per drive (of those on `layout`)
};

inline constexpr double kCyclicLoadBudgetPct = 60.0;    // room for host, HB, EMCY and SDO traffic
inline constexpr double kWithHostLoadBudgetPct = 70.0;  // room for HB, EMCY and SDO traffic

constexpr BusLoad cyclic_bus_load(const BusLoadInput& in) noexcept {
  BusLoad r{};
  auto add = [&](std::span<const PdoChannel> chans, std::uint8_t count, std::uint32_t drives,
                 double& per_drive) {
    for (std::size_t i = 0; i < count && i < chans.size(); ++i) {
      const PdoChannel& c = chans[i];
      if (!c.cyclic()) continue;
      const double every = 1.0 / c.transmission_type;
      per_drive += every * frame_bits_worst(c.mapping.bytes());
      r.nominal_bits += drives * every * frame_bits_nominal(c.mapping.bytes());
      r.frames += drives * every;
    }
  };
  const std::uint32_t probed = in.probed_drives < in.drives ? in.probed_drives : in.drives;
  const std::uint32_t plain = in.drives - probed;
  r.worst_bits = frame_bits_worst(0);
  r.nominal_bits = frame_bits_nominal(0);
  r.frames = 1;
  add(in.layout.rpdo, in.layout.rpdo_count, plain, r.rpdo_worst_bits);
  add(in.layout.tpdo, in.layout.tpdo_count, plain, r.tpdo_worst_bits);
  r.worst_bits += plain * (r.rpdo_worst_bits + r.tpdo_worst_bits);
  double probe_bits = 0;
  add(in.probe_layout.rpdo, in.probe_layout.rpdo_count, probed, probe_bits);
  add(in.probe_layout.tpdo, in.probe_layout.tpdo_count, probed, probe_bits);
  r.worst_bits += probed * probe_bits;
  r.host_bits = double(in.host_frames) * frame_bits_worst(8) /
                double(in.host_frame_periods > 0 ? in.host_frame_periods : 1);
  r.with_host_bits = r.worst_bits + r.host_bits;
  r.period_bits = double(in.bitrate) * double(in.period_us) * 1e-6;
  if (r.period_bits > 0) {
    r.worst_pct = 100.0 * r.worst_bits / r.period_bits;
    r.nominal_pct = 100.0 * r.nominal_bits / r.period_bits;
    r.with_host_pct = 100.0 * r.with_host_bits / r.period_bits;
  }
  return r;
}

// Writes the one-line summary ("bus load: 3 drives, 1000 us period, 1000000 bit/s: cyclic worst
// case 565 bits (56.5 %), with host traffic 700 bits (70.0 %), ...") into `out` (always
// NUL-terminated); returns the characters written. For the start-up print: no I/O here.
std::size_t format_bus_load(const BusLoadInput& in, const BusLoad& load,
                            std::span<char> out) noexcept;

}  // namespace hip::canopen
