// tests/hal/test_line_log.cpp: hal::LineLog, the streamed output log (hal/linux/line_log.hpp):
// lines reach the file within the flush interval of the caller's clock, only whole lines ever
// reach it, a full buffer goes at once, and a path that cannot be written is refused at open().
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "hal/linux/line_log.hpp"

namespace hip::hal {
namespace {

std::string temp_dir() {
  char tmpl[] = "/tmp/test_line_log.XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  EXPECT_NE(d, nullptr);
  return d ? d : "/tmp";
}

std::string on_disk(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

constexpr std::int64_t kMs = 1'000'000;

TEST(LineLog, LinesReachTheFileWithinTheFlushIntervalOfTheCallersClock) {
  static_assert(LineLog::kFlushIntervalNs == 50 * kMs);  // the times below
  const std::string path = temp_dir() + "/log.csv";
  LineLog log;
  ASSERT_EQ(log.open(path, "test log"), "");
  log.line("t,x", 0);
  log.line("0.000,1", 1 * kMs);
  EXPECT_EQ(on_disk(path), "");  // inside the interval: still in memory
  log.line("0.049,2", 49 * kMs);
  EXPECT_EQ(on_disk(path), "");
  log.line("0.050,3", 50 * kMs);  // the interval has passed: every line so far is on disk
  EXPECT_EQ(on_disk(path), "t,x\n0.000,1\n0.049,2\n0.050,3\n");
  log.line("0.070,4", 70 * kMs);
  log.flush_if_due(99 * kMs);
  EXPECT_EQ(on_disk(path), "t,x\n0.000,1\n0.049,2\n0.050,3\n");
  log.flush_if_due(100 * kMs);  // a quiet loop flushes on its own clock
  EXPECT_EQ(on_disk(path), "t,x\n0.000,1\n0.049,2\n0.050,3\n0.070,4\n");
  EXPECT_EQ(log.close(), "");
  EXPECT_EQ(log.lines(), 5u);
}

TEST(LineLog, ALineBuiltInPlaceReachesTheFileOnlyWhole) {
  const std::string path = temp_dir() + "/log.csv";
  LineLog log;
  ASSERT_EQ(log.open(path, "test log"), "");
  log.line("a", 0);
  log.begin_line() += "1,2,";
  log.flush();  // mid-line: the whole line before it goes, the part of a line stays
  EXPECT_EQ(on_disk(path), "a\n");
  log.begin_line() += "3";
  log.end_line(0);
  EXPECT_EQ(log.close(), "");
  EXPECT_EQ(on_disk(path), "a\n1,2,3\n");
}

TEST(LineLog, AFullBufferIsWrittenAtOnce) {
  const std::string path = temp_dir() + "/log.csv";
  LineLog log;
  ASSERT_EQ(log.open(path, "test log"), "");
  const std::string row(1000, 'x');
  std::size_t written = 0;
  while (written < LineLog::kBufferBytes) {
    log.line(row, 0);
    written += row.size() + 1;
  }
  EXPECT_EQ(on_disk(path).size(), written);
  EXPECT_EQ(on_disk(path).back(), '\n');
}

TEST(LineLog, APathThatCannotBeWrittenIsRefusedAtOpen) {
  LineLog log;
  EXPECT_EQ(log.open("/nonexistent/x.csv", "pose log"),
            "/nonexistent/x.csv: cannot write the pose log: folder '/nonexistent' does not exist");
  EXPECT_FALSE(log.is_open());
  const std::string dir = temp_dir();
  EXPECT_EQ(log.open(dir, "pose log"), dir + ": is a directory, not a pose log");
}

}  // namespace
}  // namespace hip::hal
