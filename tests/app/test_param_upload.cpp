// tests/app/test_param_upload.cpp: the parameter record's way over the bus into the controller
// node (firmware/app/param_service.hpp) against three emulated EPOS4 drives in lockstep: upload,
// read back byte for byte, used by the next boot (its controller's masses and feedforward are the
// uploaded ones); refused while the drives may move, refused when broken or out of range (nothing
// stored); a refused stored record locks motion at boot.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "firmware/app/memory_param_storage.hpp"
#include "firmware/app/param_service.hpp"
#include "firmware/model/param_record.hpp"
#include "firmware/model/params_toml.hpp"
#include "node_rig.hpp"

namespace hip::app {
namespace {

using control::Mode;
using host::Command;
using host::ParamOp;
using test::HostReplyView;
using test::NodeRig;

struct Storage {
  MemoryParamStorage<> mem;
};

// A rig whose node booted from `mem` as a port does (boot_parameters, then the node config).
struct BootedRig {
  BootParameters boot;
  NodeRig rig;
  explicit BootedRig(ParamStorage& mem)
      : boot(boot_parameters(&mem, test::bare_motor_parameters())), rig(boot.params) {
    rig.node().attach_params(&mem, boot.motion_locked);
  }
};

// A commit is answered once written, a few words per cycle (param_commit.hpp): about 170 cycles.
ParamReplyDetail request(NodeRig& rig, ParamOp op, std::uint8_t seq, std::uint16_t arg,
                         HostReplyView& r) {
  rig.send(param_control_frame(op, seq, arg));
  EXPECT_TRUE(rig.await_reply(host::id::kParamControl, seq, r, 400))
      << "no reply to op " << int(op);
  return unpack_param_detail(r.detail);
}

// Begin, one piece per cycle, commit; `skip`: a piece left out.
// (The rig keeps every reply: each request of a test has its own seq.)
ParamReplyDetail upload(NodeRig& rig, std::span<const std::uint8_t> record, HostReplyView& r,
                        int skip = -1) {
  rig.replies().clear();
  EXPECT_EQ(
      request(rig, ParamOp::kUploadBegin, 40, static_cast<std::uint16_t>(record.size()), r).result,
      ParamResult::kOk);
  int piece = 0;
  for (std::size_t off = 0; off < record.size(); off += host::kParamChunkBytes, ++piece) {
    if (piece != skip) rig.send(param_data_frame(record, off));
    rig.cycle();
  }
  return request(rig, ParamOp::kUploadCommit, 41, static_cast<std::uint16_t>(record.size()), r);
}

std::vector<std::uint8_t> read_back(NodeRig& rig, HostReplyView& r) {
  rig.bus_rx().clear();
  rig.replies().clear();
  const ParamReplyDetail d = request(rig, ParamOp::kRead, 50, 0, r);
  std::vector<std::uint8_t> out;
  if (d.result != ParamResult::kOk) return out;
  const std::size_t pieces = (d.bytes + host::kParamChunkBytes - 1) / host::kParamChunkBytes;
  auto pieces_seen = [&rig] {
    std::size_t n = 0;
    for (const hal::CanFrame& f : rig.bus_rx()) n += f.id == host::id::kParamReadData;
    return n;
  };
  // One piece per quiet period: a period with a heartbeat or an event-timer PDO carries none.
  EXPECT_TRUE(rig.run_until([&] { return pieces_seen() >= pieces; }, 600));
  out.assign(d.bytes, 0);
  std::size_t got = 0;
  for (const hal::CanFrame& f : rig.bus_rx()) {
    if (f.id != host::id::kParamReadData) continue;
    const std::size_t off = f.data[0] | f.data[1] << 8;
    for (std::size_t i = 0; i < 6 && off + i < out.size(); ++i, ++got) out[off + i] = f.data[2 + i];
  }
  EXPECT_EQ(got, out.size());
  return out;
}

// The uploaded set: the rig's bare rotors with every body ten times heavier and a payload.
model::Parameters<double> uploaded_parameters() {
  model::Parameters<double> p = test::bare_motor_parameters();
  for (auto& b : p.distal) b.mass *= 10, b.inertia *= 10;
  p.payload.mass = 2e-5;
  p.payload.com = model::Vec3<double>(0, 0, -0.1);
  p.payload.inertia = model::Vec3<double>(4e-8, 4e-8, 2e-8).asDiagonal();
  return p;
}

// The feedforward torques along a move to (0.1, -0.05, 0.05) rad, sampled every cycle.
std::vector<float> feedforward_of_a_move(NodeRig& rig) {
  rig.command(Command::kEnable, 60);
  EXPECT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 3000));
  rig.move(0.1, -0.05, 0.05, 61, 1.0);
  std::vector<float> ff;
  for (int k = 0; k < 800; ++k) {
    rig.cycle();
    const auto& t = rig.node().output().telemetry;
    for (float v : t.torque_feedforward) ff.push_back(static_cast<float>(v));
  }
  return ff;
}

TEST(ParamUpload, UploadedRecordReadsBackAndIsUsedFromTheNextBoot) {
  Storage s;
  const model::Parameters<double> p = uploaded_parameters();
  const model::RecordBytes record = model::encode_record(p);
  std::vector<float> ff_defaults;
  {
    BootedRig first(s.mem);
    EXPECT_EQ(first.boot.load.kind, LoadKind::kEmpty);
    ASSERT_TRUE(first.rig.start_up());
    HostReplyView r;
    const ParamReplyDetail d = upload(first.rig, record, r);
    EXPECT_EQ(r.result, host::RefusalReason::kAccepted) << param_result_name(d.result);
    EXPECT_EQ(d.bytes, record.size());
    EXPECT_EQ(first.rig.node().params().stores(), 1u);
    const std::vector<std::uint8_t> back = read_back(first.rig, r);
    EXPECT_EQ(back, std::vector<std::uint8_t>(record.begin(), record.end()));
    model::Parameters<double> decoded{};
    ASSERT_TRUE(model::decode_record(back, decoded).ok());
    EXPECT_EQ(model::to_toml(decoded), model::to_toml(p));
    // The running controller keeps the parameters it booted with.
    EXPECT_EQ(first.rig.node().controller().config().parameters.distal[0].mass,
              static_cast<Real>(test::bare_motor_parameters().distal[0].mass));
    ff_defaults = feedforward_of_a_move(first.rig);
  }
  BootedRig second(s.mem);
  ASSERT_EQ(second.boot.load.kind, LoadKind::kOk);
  EXPECT_TRUE(model::identical(second.boot.params, p));
  const auto& used = second.rig.node().controller().config().parameters;
  EXPECT_EQ(used.distal[0].mass, static_cast<Real>(p.distal[0].mass));
  EXPECT_EQ(used.payload.mass, static_cast<Real>(p.payload.mass));
  const NodeConfig expected = make_node_config(p);
  for (std::size_t i = 0; i < 3; ++i) {  // gains derived from the uploaded mass matrix
    EXPECT_EQ(second.rig.node().controller().config().gains[i].kp, expected.controller.gains[i].kp);
    EXPECT_NE(second.rig.node().controller().config().gains[i].kp,
              make_node_config(test::bare_motor_parameters()).controller.gains[i].kp);
  }
  ASSERT_TRUE(second.rig.start_up());
  const std::vector<float> ff_uploaded = feedforward_of_a_move(second.rig);
  ASSERT_EQ(ff_uploaded.size(), ff_defaults.size());
  double largest_difference = 0, largest = 0;
  for (std::size_t i = 0; i < ff_uploaded.size(); ++i) {
    largest_difference =
        std::max(largest_difference, std::abs(double(ff_uploaded[i]) - ff_defaults[i]));
    largest = std::max(largest, std::abs(double(ff_defaults[i])));
  }
  // Lockstep is deterministic: the ten times heavier distal links and the payload change the
  // feedforward by 0.166 of its peak along this move.
  EXPECT_NEAR(largest_difference / largest, 0.166, 0.01)
      << "the next boot's feedforward must follow the uploaded masses";
}

// The medium as the node sees it, counting what each cycle does to it: the words programmed in
// the pass and the erases.
class CountingStorage final : public ParamStorage {
 public:
  std::size_t slot_size() const noexcept override { return mem.slot_size(); }
  bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept override {
    return mem.read(slot, offset, out);
  }
  bool erase(std::size_t slot) noexcept override {
    ++erases;
    return mem.erase(slot);
  }
  bool program(std::size_t slot, std::size_t offset,
               std::span<const std::uint8_t> data) noexcept override {
    words_this_pass += static_cast<int>(data.size() / 4);
    return mem.program(slot, offset, data);
  }
  MemoryParamStorage<8192> mem;
  int erases = 0;
  int words_this_pass = 0;
};

// No pass erases or programs more than ParamCommit::kWordsPerPass words during a commit, an
// erase (the erase marker) or a second upload in the same session; the only erases are the
// boot's (the spare slot, before the cycle).
TEST(ParamUpload, ACommitProgramsAFewWordsAPassAndNeverErases) {
  CountingStorage s;
  s.mem.slot(0).fill(0x00);  // a slot that is not blank: the boot erases it
  int boot_erases = 0;
  {
    BootedRig b(s);
    boot_erases = s.erases;
    EXPECT_EQ(boot_erases, 1);
    ASSERT_TRUE(b.rig.start_up());
    const model::RecordBytes record = model::encode_record(uploaded_parameters());
    HostReplyView r;
    int most = 0, passes = 0, total = 0;
    auto watch = [&](ParamOp op, std::uint8_t seq, std::uint16_t arg) {
      b.rig.send(param_control_frame(op, seq, arg));
      most = passes = total = 0;
      for (int k = 0; k < 400; ++k) {
        s.words_this_pass = 0;
        b.rig.cycle();
        most = std::max(most, s.words_this_pass);
        total += s.words_this_pass;
        passes += s.words_this_pass > 0;
        for (const HostReplyView& v : b.rig.replies())
          if (v.command_id == host::id::kParamControl && v.seq == seq) return v;
      }
      ADD_FAILURE() << "no reply to op " << int(op);
      return HostReplyView{};
    };
    for (int n = 0; n < 2; ++n) {  // two uploads in one session
      EXPECT_EQ(request(b.rig, ParamOp::kUploadBegin, static_cast<std::uint8_t>(80 + 4 * n),
                        model::kRecordBytes, r)
                    .result,
                ParamResult::kOk);
      for (std::size_t off = 0; off < record.size(); off += host::kParamChunkBytes) {
        b.rig.send(param_data_frame(record, off));
        b.rig.cycle();
      }
      const HostReplyView c =
          watch(ParamOp::kUploadCommit, static_cast<std::uint8_t>(81 + 4 * n), model::kRecordBytes);
      EXPECT_EQ(c.result, host::RefusalReason::kAccepted);
      EXPECT_EQ(most, ParamCommit::kWordsPerPass);
      EXPECT_EQ(total, static_cast<int>(3 + model::kRecordBytes / 4));  // header, record, commit
      EXPECT_EQ(passes, (total + ParamCommit::kWordsPerPass - 1) / ParamCommit::kWordsPerPass);
      std::printf(
          "param_commit: record_bytes=%zu words=%d passes_programming=%d "
          "max_words_per_pass=%d erases=%d\n",
          record.size(), total, passes, most, s.erases - boot_erases);
    }
    EXPECT_EQ(b.rig.node().params().stores(), 2u);
    const HostReplyView e = watch(ParamOp::kErase, 90, 0);
    EXPECT_EQ(e.result, host::RefusalReason::kAccepted);
    EXPECT_EQ(total, 3);  // the erase marker: header and commit word
    EXPECT_EQ(s.erases, boot_erases);
  }
  BootedRig next(s);
  EXPECT_EQ(next.boot.load.kind, LoadKind::kEmpty);  // erased: the compiled-in defaults
}

TEST(ParamUpload, RefusedWhileTheDrivesMayMove) {
  Storage s;
  BootedRig b(s.mem);
  ASSERT_TRUE(b.rig.start_up());
  b.rig.command(Command::kEnable, 1);
  ASSERT_TRUE(
      b.rig.run_until([&] { return b.rig.node().controller().mode() == Mode::kEnabled; }, 3000));
  HostReplyView r;
  EXPECT_EQ(request(b.rig, ParamOp::kUploadBegin, 2, model::kRecordBytes, r).result,
            ParamResult::kMayMove);
  EXPECT_EQ(r.result, host::RefusalReason::kWrongMode);
  EXPECT_EQ(request(b.rig, ParamOp::kErase, 3, 0, r).result, ParamResult::kMayMove);
  EXPECT_EQ(s.mem.erases(), 0);
}

TEST(ParamUpload, BrokenOrOutOfRangeUploadsStoreNothing) {
  Storage s;
  BootedRig b(s.mem);
  ASSERT_TRUE(b.rig.start_up());
  HostReplyView r;
  const model::RecordBytes good = model::encode_record(uploaded_parameters());
  ParamReplyDetail d = upload(b.rig, good, r, 17);  // piece 17 lost
  EXPECT_EQ(d.result, ParamResult::kTransfer);
  EXPECT_EQ(d.bytes, 17 * host::kParamChunkBytes);
  EXPECT_EQ(r.result, host::RefusalReason::kMalformed);
  model::Parameters<double> bad = uploaded_parameters();
  bad.platform.mass = -1;
  d = upload(b.rig, model::encode_record(bad), r);
  EXPECT_EQ(d.result, ParamResult::kRecordRefused);
  EXPECT_EQ(d.status, static_cast<std::uint8_t>(model::RecordStatus::kValue));
  EXPECT_EQ(r.result, host::RefusalReason::kOutOfRange);
  model::RecordBytes corrupt = good;
  corrupt[200] ^= 1;
  d = upload(b.rig, corrupt, r);
  EXPECT_EQ(d.status, static_cast<std::uint8_t>(model::RecordStatus::kCrc));
  EXPECT_EQ(request(b.rig, ParamOp::kUploadCommit, 9, model::kRecordBytes, r).result,
            ParamResult::kNotOpen);
  EXPECT_EQ(s.mem.erases(), 0);  // the medium was never touched
  EXPECT_EQ(request(b.rig, ParamOp::kRead, 10, 0, r).result, ParamResult::kNoRecord);
}

TEST(ParamUpload, ARefusedStoredRecordLocksMotionUntilAValidOneBoots) {
  Storage s;
  model::RecordBytes r0 = model::encode_record(uploaded_parameters());
  r0[100] ^= 0x80;
  ASSERT_EQ(ParamStore(s.mem).store(r0), StoreStatus::kOk);
  {
    BootedRig b(s.mem);
    EXPECT_TRUE(b.boot.motion_locked);
    ASSERT_TRUE(b.rig.start_up());
    HostReplyView r;
    b.rig.command(Command::kEnable, 5);
    ASSERT_TRUE(b.rig.await_reply(host::id::kCommand, 5, r));
    EXPECT_EQ(r.result, host::RefusalReason::kParametersRefused);
    b.rig.run(300);
    EXPECT_EQ(b.rig.node().controller().mode(), Mode::kReady);
    EXPECT_TRUE(b.rig.drives_in(canopen::cia402::State::kSwitchOnDisabled) ||
                b.rig.drives_in(canopen::cia402::State::kReadyToSwitchOn));
    // The way out: upload a valid record; still locked until the node restarts.
    EXPECT_EQ(upload(b.rig, model::encode_record(uploaded_parameters()), r).result,
              ParamResult::kOk);
    b.rig.command(Command::kEnable, 6);
    ASSERT_TRUE(b.rig.await_reply(host::id::kCommand, 6, r));
    EXPECT_EQ(r.result, host::RefusalReason::kParametersRefused);
  }
  BootedRig next(s.mem);
  EXPECT_FALSE(next.boot.motion_locked);
  ASSERT_TRUE(next.rig.start_up());
  next.rig.command(Command::kEnable, 7);
  EXPECT_TRUE(next.rig.run_until(
      [&] { return next.rig.node().controller().mode() == Mode::kEnabled; }, 3000));
}

}  // namespace
}  // namespace hip::app
