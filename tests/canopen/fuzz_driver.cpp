// tests/canopen/fuzz_driver.cpp: a deterministic stand-in for libFuzzer when the compiler has no
// -fsanitize=fuzzer (g++): feeds LLVMFuzzerTestOneInput a fixed seed corpus, then random and
// mutated inputs from a seeded generator. `fuzz_pdo_decoder_driver [iterations] [seed]`; the
// default test runs a short form, the `long` label a long one. Same inputs every run.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  const unsigned long long iterations = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 100000ULL;
  const unsigned long long seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 4ULL;
  // Seeds: the master's real TPDOs (position only; statusword only; both), and a length error.
  const std::vector<std::vector<std::uint8_t>> seeds = {
      {1, 1, 0, 0, 32, 0x10, 0x20, 0x30, 0x40},
      {1, 0, 0, 0, 16, 0x37, 0x12},
      {2, 0, 0, 0, 16, 1, 0, 0, 32, 0x37, 0x12, 1, 2, 3, 4},
      {2, 0, 0, 0, 16, 1, 0, 0, 32, 0x37, 0x12, 1, 2, 3},
      {3, 3, 0, 0, 16, 4, 0, 0, 8, 2, 0, 0, 32, 1, 2, 3, 4, 5, 6, 7},
      // libFuzzer found this one (statusword mapped twice): tests/canopen/fuzz_corpus/.
      {0xa2, 0x0, 0x5, 0x0, 0x10, 0x0, 0x18, 0x18, 0x10, 0x0, 0x18, 0xa2, 0x18},
  };
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> buf;
  for (const auto& s : seeds) LLVMFuzzerTestOneInput(s.data(), s.size());
  for (unsigned long long i = 0; i < iterations; ++i) {
    if (i % 2 == 0) {  // mutate a seed
      buf = seeds[rng() % seeds.size()];
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        switch (rng() % 3) {
          case 0:
            if (!buf.empty())
              buf[rng() % buf.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
            break;
          case 1:
            buf.push_back(static_cast<std::uint8_t>(rng()));
            break;
          default:
            if (!buf.empty()) buf.pop_back();
            break;
        }
      }
    } else {  // fresh random input
      buf.resize(rng() % 48);
      for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
    }
    LLVMFuzzerTestOneInput(buf.data(), buf.size());
  }
  std::printf("fuzz_pdo_decoder: %llu inputs (seed %llu), no property violated\n",
              iterations + seeds.size(), seed);
  return 0;
}
