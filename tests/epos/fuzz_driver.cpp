// tests/epos/fuzz_driver.cpp: runs the libFuzzer target deterministically without libFuzzer (g++
// builds): seed inputs that drive real SDO/PDO sessions, then random and mutated inputs from a
// fixed-seed generator. `fuzz_driver [iterations] [seed]`; prints what it ran.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

// A frame in the target's input format: selector, then bytes. kind 0 SDO, 1 RPDO, 2 NMT/SYNC.
void frame(std::vector<std::uint8_t>& in, int kind, std::vector<std::uint8_t> bytes,
           int extra = 0) {
  in.push_back(static_cast<std::uint8_t>(kind | (bytes.size() << 2) | extra));
  in.insert(in.end(), bytes.begin(), bytes.end());
}

std::vector<std::vector<std::uint8_t>> seeds() {
  std::vector<std::vector<std::uint8_t>> s;
  std::vector<std::uint8_t> a;
  // Segmented upload of 100A, remap RPDO1 to {6040, 6071}, start, enable over PDOs.
  frame(a, 0, {0x40, 0x0A, 0x10, 0, 0, 0, 0, 0});
  frame(a, 0, {0x60, 0, 0, 0, 0, 0, 0, 0});
  frame(a, 0, {0x70, 0, 0, 0, 0, 0, 0, 0});
  frame(a, 0, {0x2F, 0x00, 0x16, 0, 0, 0, 0, 0});
  frame(a, 0, {0x23, 0x00, 0x16, 1, 0x10, 0, 0x40, 0x60});
  frame(a, 0, {0x23, 0x00, 0x16, 2, 0x10, 0, 0x71, 0x60});
  frame(a, 0, {0x2F, 0x00, 0x16, 0, 2, 0, 0, 0});
  frame(a, 0, {0x2F, 0x60, 0x60, 0, 10, 0, 0, 0});
  frame(a, 2, {0x01, 0x00});
  frame(a, 1, {0x06, 0x00, 0x00, 0x00});
  a.push_back(0x03);
  frame(a, 1, {0x0F, 0x00, 0x20, 0x00});
  frame(a, 2, {}, 0x40);
  for (int i = 0; i < 8; ++i) a.push_back(0x83);
  s.push_back(a);
  std::vector<std::uint8_t> b;
  // Segmented download of 6065 with toggles, then a block command.
  frame(b, 0, {0x21, 0x65, 0x60, 0, 4, 0, 0, 0});
  frame(b, 0, {0x00 | (4 << 1), 1, 2, 3, 0, 0, 0, 0});
  frame(b, 0, {0x10 | (6 << 1) | 1, 4, 0, 0, 0, 0, 0, 0});
  frame(b, 0, {0xC0, 0, 0, 0, 0, 0, 0, 0});
  s.push_back(b);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const long iterations = argc > 1 ? std::atol(argv[1]) : 20000;
  const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1;
  std::mt19937_64 rng(seed);
  const auto corpus = seeds();
  for (const auto& s : corpus) LLVMFuzzerTestOneInput(s.data(), s.size());
  std::size_t bytes = 0;
  for (long i = 0; i < iterations; ++i) {
    std::vector<std::uint8_t> in;
    if (i % 2 == 0) {  // mutate a seed: flip, insert, delete, splice bytes
      in = corpus[static_cast<std::size_t>(rng() % corpus.size())];
      const int edits = 1 + static_cast<int>(rng() % 8);
      for (int e = 0; e < edits && !in.empty(); ++e) {
        const std::size_t at = rng() % in.size();
        switch (rng() % 4) {
          case 0:
            in[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
            break;
          case 1:
            in.insert(in.begin() + static_cast<std::ptrdiff_t>(at),
                      static_cast<std::uint8_t>(rng()));
            break;
          case 2:
            in.erase(in.begin() + static_cast<std::ptrdiff_t>(at));
            break;
          default:
            in[at] = static_cast<std::uint8_t>(rng());
            break;
        }
      }
    } else {  // random frames
      in.resize(rng() % 200);
      for (auto& b : in) b = static_cast<std::uint8_t>(rng());
    }
    bytes += in.size();
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
  std::printf("fuzz_driver: %ld inputs (%zu bytes), seed %lu: no invariant violated\n", iterations,
              bytes, seed);
  return 0;
}
