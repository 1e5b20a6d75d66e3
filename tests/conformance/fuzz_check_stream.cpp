// Fuzz target: the stream checker on arbitrary bytes (text or FBA, by content). It must
// return a report (never crash, hang or throw), every failed check must say why, and the
// MD5 must be there exactly when the stream reads to its end.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "m4face/conformance/stream.h"

using namespace m4face::conformance;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  StreamCheckSettings s;
  s.max_frames = 2000;
  s.frame_crcs = (size & 1) != 0;
  s.verify_md5 = "00000000000000000000000000000000";
  Report r;
  const StreamFacts f = check_stream(std::span<const uint8_t>(data, size), "fuzz", s, r);
  if (r.checks.empty() || r.ok()) std::abort();  // verify against zeros always fails
  if (f.read_to_end != (f.md5.size() == 32)) std::abort();
  if (s.frame_crcs && f.frame_crcs.size() != static_cast<size_t>(f.frames)) std::abort();
  for (const Check& c : r.checks)
    if (c.applicable && !c.pass && c.message.empty() && c.location.empty()) std::abort();
  (void)to_json(r);
  return 0;
}
