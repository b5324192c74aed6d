// tests/common/baseline.hpp: stored baselines for measured figures (tracking error, ratios), kept
// and reviewed like the golden CAN transcripts. A figure is asserted within a factor of its
// baseline both ways: a regression fails, and so does an improvement nobody recorded, so the
// stored figures (and the README, which quotes them) stay the truth.
// One file per figure in tests/baselines/ (so tests running in parallel never write the same
// file): a comment line saying what it is and the value on the next line.
// Regenerating, only after a reviewed, intended change:
//   HIP_UPDATE_BASELINE=1 ctest --test-dir build -R <test>; git diff tests/baselines/
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#ifndef HIP_BASELINE_DIR
#error "HIP_BASELINE_DIR must name tests/baselines (set by the test's CMakeLists.txt)"
#endif

namespace hip::test {

inline std::string baseline_path(const std::string& key) {
  return std::string(HIP_BASELINE_DIR) + "/" + key + ".txt";
}

// Asserts `measured` within [baseline / factor, baseline * factor] (positive figures only).
inline void expect_near_baseline(const std::string& key, const std::string& what, double measured,
                                 double factor = 1.5) {
  const std::string path = baseline_path(key);
  if (const char* u = std::getenv("HIP_UPDATE_BASELINE"); u != nullptr && std::string(u) == "1") {
    std::ofstream out(path);
    char value[64];
    std::snprintf(value, sizeof value, "%.6g", measured);
    out << "# " << what << "\n" << value << "\n";
    ASSERT_TRUE(out.good()) << "could not write " << path;
    std::printf("[baseline] %s = %s written to %s\n", key.c_str(), value, path.c_str());
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing baseline " << path << " (HIP_UPDATE_BASELINE=1 to create it)";
  std::string line;
  double baseline = 0;
  bool found = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    found = static_cast<bool>(is >> baseline);
    break;
  }
  ASSERT_TRUE(found && baseline > 0) << path << ": no positive value";
  std::printf("[baseline] %s: measured %.6g, baseline %.6g (ratio %.3f, allowed %.2fx)\n",
              key.c_str(), measured, baseline, measured / baseline, factor);
  EXPECT_LE(measured, baseline * factor)
      << what << ": " << measured << " against the baseline " << baseline << " (" << path << ")";
  EXPECT_GE(measured, baseline / factor)
      << what << ": " << measured << " against the baseline " << baseline << " (" << path
      << "): better than recorded; update the baseline";
}

}  // namespace hip::test
