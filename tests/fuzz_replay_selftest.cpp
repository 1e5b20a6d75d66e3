// A fuzz target that tests the replay driver itself (tests/fuzz_replay_check.cmake): an
// input that starts with "leak" leaks a block, one that starts with "crash" aborts, every
// other input does nothing.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

namespace {
char* volatile g_block = nullptr;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view s(reinterpret_cast<const char*>(data), size);
  if (s.starts_with("leak")) {
    g_block = new char[13];  // the only pointer to it is overwritten: a leak
    g_block = nullptr;
  }
  if (s.starts_with("crash")) std::abort();
  return 0;
}
