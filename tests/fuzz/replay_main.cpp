// Runs a fuzz entry point without libFuzzer, so every build exercises it: each seed file given
// on the command line (files or folders), then 10,000 inputs from a fixed seed, half of them
// mutated seeds and half random bytes.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

bool readFile(const std::filesystem::path& p, Bytes* out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

// A few of libFuzzer's simplest mutations: flip, replace, insert, erase, duplicate a slice.
Bytes mutate(Bytes b, std::mt19937_64& rng) {
  const int steps = 1 + static_cast<int>(rng() % 8);
  for (int s = 0; s < steps; ++s) {
    const std::size_t at = b.empty() ? 0 : rng() % b.size();
    switch (rng() % 5) {
      case 0:
        if (!b.empty()) b[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        if (!b.empty()) b[at] = static_cast<std::uint8_t>(rng());
        break;
      case 2:
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng()));
        break;
      case 3:
        if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(at));
        break;
      case 4:
        if (!b.empty()) {
          const std::size_t len = std::min<std::size_t>(1 + rng() % 16, b.size() - at);
          const Bytes slice(b.begin() + static_cast<std::ptrdiff_t>(at),
                            b.begin() + static_cast<std::ptrdiff_t>(at + len));
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(rng() % (b.size() + 1)), slice.begin(),
                   slice.end());
        }
        break;
    }
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Bytes> seeds;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(arg)) {
      for (const auto& e : std::filesystem::directory_iterator(arg))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());  // same order on every machine
    } else {
      files.push_back(arg);
    }
    for (const auto& f : files) {
      Bytes b;
      if (!readFile(f, &b)) {
        std::fprintf(stderr, "%s: cannot read seed\n", f.string().c_str());
        return 2;
      }
      seeds.push_back(std::move(b));
    }
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "usage: %s <seed file or folder>...\n", argv[0]);
    return 2;
  }
  for (const Bytes& s : seeds) LLVMFuzzerTestOneInput(s.data(), s.size());

  std::mt19937_64 rng(0x5C10);
  constexpr int kRandomInputs = 10000;
  for (int i = 0; i < kRandomInputs; ++i) {
    Bytes b;
    if (i % 2 == 0) {
      b = mutate(seeds[rng() % seeds.size()], rng);
    } else {
      b.resize(rng() % 257);
      for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    }
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  std::printf("%zu seeds and %d generated inputs ran clean\n", seeds.size(), kRandomInputs);
  return 0;
}
