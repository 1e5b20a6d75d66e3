// Replay driver for fuzz targets when libFuzzer is not available (gcc builds, CI).
//   <target>_replay [--mutations N] [--seed S] PATH...
// Runs LLVMFuzzerTestOneInput on every file of each PATH (a file or a folder), then on N
// random mutations (bit flips, byte changes, truncations, splices, insertions) of those
// inputs. Each input is copied into an exact-size heap buffer so that over-reads are seen
// by AddressSanitizer builds. Exits 0 when every input ran to completion.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {
void run_one(const std::vector<uint8_t>& input) {
  std::unique_ptr<uint8_t[]> buf(new uint8_t[input.size() ? input.size() : 1]);
  std::copy(input.begin(), input.end(), buf.get());
  LLVMFuzzerTestOneInput(buf.get(), input.size());
}

std::vector<uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<uint8_t> mutate(std::vector<uint8_t> in, const std::vector<std::vector<uint8_t>>& all,
                            std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n ? static_cast<size_t>(rng() % n) : 0; };
  int rounds = 1 + static_cast<int>(rng() % 4);
  for (int r = 0; r < rounds; ++r) {
    switch (rng() % 6) {
      case 0:
        if (!in.empty()) in[pick(in.size())] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;
      case 1:
        if (!in.empty()) in[pick(in.size())] = static_cast<uint8_t>(rng());
        break;
      case 2:
        in.resize(pick(in.size() + 1));
        break;
      case 3: {
        const auto& other = all[pick(all.size())];
        if (!other.empty()) {
          size_t a = pick(other.size()), n = pick(other.size() - a + 1);
          in.insert(in.begin() + static_cast<std::ptrdiff_t>(pick(in.size() + 1)),
                    other.begin() + static_cast<std::ptrdiff_t>(a),
                    other.begin() + static_cast<std::ptrdiff_t>(a + n));
        }
        break;
      }
      case 4: {
        static const char* tokens[] = {"0", "-1", "99999999999", "\n", "\r\n", " ", "#", "\t",
                                       "2.1", "1e9", "nan", "\x00\x00\x01\xba"};
        std::string t = tokens[pick(std::size(tokens))];
        in.insert(in.begin() + static_cast<std::ptrdiff_t>(pick(in.size() + 1)), t.begin(),
                  t.end());
        break;
      }
      case 5:
        if (in.size() > 1) {
          size_t a = pick(in.size()), n = pick(in.size() - a + 1);
          in.erase(in.begin() + static_cast<std::ptrdiff_t>(a),
                   in.begin() + static_cast<std::ptrdiff_t>(a + n));
        }
        break;
    }
  }
  return in;
}
}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  unsigned long long seed = 1;
  std::vector<std::vector<uint8_t>> inputs;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(a))
        if (e.is_regular_file()) inputs.push_back(read_file(e.path()));
    } else {
      inputs.push_back(read_file(a));
    }
  }
  if (inputs.empty()) inputs.emplace_back();
  for (const auto& in : inputs) run_one(in);
  std::mt19937_64 rng(seed);
  for (long m = 0; m < mutations; ++m) run_one(mutate(inputs[m % inputs.size()], inputs, rng));
  std::printf("replayed %zu inputs and %ld mutations\n", inputs.size(), mutations);
  return 0;
}
