// host_tools/hipctl/params_command.cpp: `hipctl params upload FILE.toml`, `hipctl params read
// [--out FILE.toml]`, `hipctl params erase`: the rig's parameter file to the controller node's
// storage and back (firmware/app/param_service.hpp: the transfer; firmware/model/param_record.hpp:
// the record). The file is loaded and checked here first with the same loader and checks as
// hip-firmware --config (bad input, exit 2, before the bus is opened), then sent as the binary
// record in 6-byte pieces paced at one frame per millisecond (the status frames' budget); the
// controller checks it again fully and stores it only while its drives are off; it is used from
// the controller's next boot. read fetches the stored record, checks its CRC and values, and
// prints it as TOML (or writes --out); a record the controller would refuse is a failure (exit 1)
// naming why.
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/param_service.hpp"
#include "firmware/model/param_record.hpp"
#include "firmware/model/params_toml.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;
using app::ParamResult;

// Storing waits for the medium: a flash sector erase on the STM32F405 takes up to seconds.
constexpr double kStoreTimeoutS = 10.0;

struct ParamsArgs {
  std::string bus = kDefaultBus, file, out;
  double timeout = 0.5;
};

std::string result_text(const HostReplyInfo& r) {
  const app::ParamReplyDetail d = app::unpack_param_detail(r.detail);
  std::string s = r.text();
  if (d.result == ParamResult::kOk) return s;
  s += fmt::format(": {}", app::param_result_name(d.result));
  if (d.result == ParamResult::kRecordRefused)
    s +=
        fmt::format(" ({})", model::record_status_name(static_cast<model::RecordStatus>(d.status)));
  if (d.result == ParamResult::kStoreFailed)
    s += fmt::format(" ({})", app::store_status_name(static_cast<app::StoreStatus>(d.status)));
  if (d.result == ParamResult::kTransfer) s += fmt::format(" at byte {}", d.bytes);
  return s;
}

HostReplyInfo param_request(HostClient& c, host::ParamOp op, std::uint16_t arg,
                            std::string_view what) {
  return c.request(app::param_control_frame(op, 0, arg), what);
}

void run_upload(const ParamsArgs& a) {
  const model::Parameters<double> p = load_parameters_or_default(a.file);
  const model::RecordBytes record = model::encode_record(p);
  const auto size = static_cast<std::uint16_t>(record.size());
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  const HostReplyInfo b =
      param_request(c, host::ParamOp::kUploadBegin, size, "params upload begin");
  if (!b.accepted()) throw Failure(fmt::format("params upload {}: {}", a.file, result_text(b)));
  auto next = std::chrono::steady_clock::now();
  for (std::size_t off = 0; off < record.size(); off += host::kParamChunkBytes) {
    next += std::chrono::milliseconds(1);
    const double left =
        std::chrono::duration<double>(next - std::chrono::steady_clock::now()).count();
    if (left > 0) c.watch(left, nullptr);
    c.send(app::param_data_frame(record, off));
  }
  c.set_timeout(std::max(a.timeout, kStoreTimeoutS));
  const HostReplyInfo r =
      param_request(c, host::ParamOp::kUploadCommit, size, "params upload commit");
  if (!r.accepted()) throw Failure(fmt::format("params upload {}: {}", a.file, result_text(r)));
  const std::uint32_t crc =
      model::crc32(std::span<const std::uint8_t>(record).subspan(model::kRecordHeaderBytes));
  fmt::print(
      "params upload {}: stored ({} bytes, record version {}, CRC 0x{:08X}); the controller uses "
      "it "
      "from its next boot\n",
      a.file, record.size(), model::kRecordVersion, crc);
}

std::vector<std::uint8_t> fetch(HostClient& c) {
  const HostReplyInfo r = param_request(c, host::ParamOp::kRead, 0, "params read");
  if (!r.accepted()) throw Failure(fmt::format("params read: {}", result_text(r)));
  const std::size_t n = app::unpack_param_detail(r.detail).bytes;
  std::vector<std::uint8_t> bytes(n, 0);
  std::vector<bool> have((n + host::kParamChunkBytes - 1) / host::kParamChunkBytes, false);
  std::size_t pieces = 0;
  const hal::Clock& clock = hal::monotonic_clock();
  // About one piece per millisecond, and a period with other traffic carries none.
  const hal::Nanos end =
      clock.now() + static_cast<hal::Nanos>((c.timeout() + 0.002 * have.size()) * 1e9);
  while (pieces < have.size()) {
    hal::CanFrame f;
    const hal::RecvResult rr = c.bus().receive(f, end);
    if (rr.status == hal::RecvStatus::kDown || rr.status == hal::RecvStatus::kIoError)
      throw Failure(fmt::format("bus '{}': receive failed", c.spec()));
    if (rr.status != hal::RecvStatus::kFrame) {
      if (clock.now() >= end) break;
      continue;
    }
    if (f.id != host::id::kParamReadData || f.len != 8 || f.extended) continue;
    const std::size_t off = std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8;
    if (off % host::kParamChunkBytes != 0 || off >= n || have[off / host::kParamChunkBytes])
      continue;
    have[off / host::kParamChunkBytes] = true;
    ++pieces;
    for (std::size_t i = 0; i < host::kParamChunkBytes && off + i < n; ++i)
      bytes[off + i] = f.data[2 + i];
  }
  if (pieces < have.size())
    throw Failure(fmt::format("params read: {} of {} pieces of the record arrived on {}", pieces,
                              have.size(), c.spec()));
  return bytes;
}

void run_read(const ParamsArgs& a) {
  if (!a.out.empty()) {
    const std::string e = hal::check_output_path(a.out, "--out");
    if (!e.empty()) throw BadInput(e);
  }
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  const std::vector<std::uint8_t> bytes = fetch(c);
  model::Parameters<double> p{};
  const model::RecordResult r = model::decode_record(bytes, p);
  if (!r.ok()) {
    std::string why(model::record_status_name(r.status));
    if (r.status == model::RecordStatus::kValue)
      why += fmt::format(" ({}: {})", r.check.key_view(), model::problem_text(r.check.problem));
    if (r.status == model::RecordStatus::kVersion) why += fmt::format(" {}", r.version);
    throw Failure(
        fmt::format("params read: the stored record ({} bytes) is refused: {}", bytes.size(), why));
  }
  const std::string toml = model::to_toml(p);
  if (a.out.empty()) {
    fmt::print("{}", toml);
    return;
  }
  std::ofstream out(a.out);
  out << toml;
  if (!out.flush()) throw Failure(fmt::format("--out {}: write failed", a.out));
  fmt::print("params read: {} bytes, record version {}, written to {}\n", bytes.size(), r.version,
             a.out);
}

void run_erase(const ParamsArgs& a) {
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  c.set_timeout(std::max(a.timeout, kStoreTimeoutS));
  const HostReplyInfo r = param_request(c, host::ParamOp::kErase, 0, "params erase");
  if (!r.accepted()) throw Failure(fmt::format("params erase: {}", result_text(r)));
  fmt::print(
      "params erase: no record stored; the controller uses its compiled-in defaults from its next "
      "boot\n");
}

}  // namespace

void add_params_command(CLI::App& app) {
  auto* grp = app.add_subcommand("params", "the rig's parameter file in the controller's storage");
  grp->require_subcommand(1);
  auto a = std::make_shared<ParamsArgs>();
  auto common = [a](CLI::App* cmd) {
    cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
    cmd->add_option("--timeout", a->timeout, "seconds to wait for each answer")
        ->capture_default_str()
        ->check(port::finite_in(0.001, 60, "seconds"));
  };
  auto* up = grp->add_subcommand(
      "upload",
      "check FILE.toml, send it; stored while the drives are off, used from the next boot");
  up->add_option("FILE", a->file, "parameter file (TOML, as hip-firmware --config)")->required();
  common(up);
  up->callback([a] { run_upload(*a); });
  auto* rd = grp->add_subcommand("read", "the stored record, checked, as TOML");
  rd->add_option("--out", a->out, "write the TOML here instead of stdout");
  common(rd);
  rd->callback([a] { run_read(*a); });
  auto* er = grp->add_subcommand(
      "erase", "erase the stored record (the next boot uses the compiled-in defaults)");
  common(er);
  er->callback([a] { run_erase(*a); });
}

}  // namespace hip::tools
