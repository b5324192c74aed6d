// tests/epos/bench_epos.cpp: cost of the emulator in the simulator's inner loop: one 100 us drive
// step (CSV cascade + supervision) against one 1 ms cycle of a CST drive (SYNC with a synchronous
// TPDO of 8 bytes and an RPDO), so the real-time budget of epos-sim (3 drives at 10 kHz) and of
// lockstep runs can be read off one report. Registered as a ctest (label bench) in a short form.
#include <benchmark/benchmark.h>

#include "firmware/canopen/epos4_objects.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/simple_motor.hpp"

namespace {

using namespace hip;
using namespace hip::sim::epos;

void sdo_write(Epos4Drive& d, std::uint16_t index, std::uint8_t sub, std::uint32_t v, int size) {
  hal::CanFrame f;
  f.id = 0x601;
  f.len = 8;
  f.data = {static_cast<std::uint8_t>(0x23 | ((4 - size) << 2)),
            static_cast<std::uint8_t>(index),
            static_cast<std::uint8_t>(index >> 8),
            sub,
            static_cast<std::uint8_t>(v),
            static_cast<std::uint8_t>(v >> 8),
            static_cast<std::uint8_t>(v >> 16),
            static_cast<std::uint8_t>(v >> 24)};
  d.on_frame(f, 0);
}

void BM_DriveStepCsv(benchmark::State& state) {
  FrameQueue out;
  Epos4Drive d(1, out);
  SimpleMotor m;
  d.power_on(0);
  sdo_write(d, 0x6060, 0, 9, 1);
  sdo_write(d, 0x6040, 0, 0x06, 2);
  sdo_write(d, 0x6040, 0, 0x0F, 2);
  sdo_write(d, 0x60FF, 0, 1000, 4);
  hal::Nanos now = 0;
  for (auto _ : state) {
    const sim::MotorCommand c = d.step(now, 100'000, m.feedback());
    m.advance(c, 1e-4);
    now += 100'000;
    out.frames.clear();
  }
}
BENCHMARK(BM_DriveStepCsv);

void BM_SyncCycleCst(benchmark::State& state) {
  FrameQueue out;
  Epos4Drive d(1, out);
  SimpleMotor m;
  d.power_on(0);
  sdo_write(d, 0x6060, 0, 10, 1);
  sdo_write(d, 0x1800, 2, 1, 1);
  sdo_write(d, 0x1400, 2, 1, 1);
  hal::CanFrame start;
  start.len = 2;
  start.data[0] = 0x01;
  d.on_frame(start, 0);
  hal::CanFrame sync;
  sync.id = 0x080;
  hal::CanFrame rpdo;
  rpdo.id = 0x201;
  rpdo.len = 2;
  rpdo.data[0] = 0x0F;
  hal::Nanos now = 0;
  for (auto _ : state) {
    d.on_frame(rpdo, now);
    d.on_frame(sync, now);
    for (int i = 0; i < 10; ++i) {
      const sim::MotorCommand c = d.step(now, 100'000, m.feedback());
      m.advance(c, 1e-4);
      now += 100'000;
    }
    out.frames.clear();
  }
}
BENCHMARK(BM_SyncCycleCst);

}  // namespace

BENCHMARK_MAIN();
