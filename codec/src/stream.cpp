// open_fap_stream(): tells the two formats apart by their first bytes, not by file name.
#include "m4face/codec/stream.h"

#include "byte_source.h"
#include "fap_text_reader.h"
#include "fba_stream.h"

namespace m4face::codec {

Result<std::unique_ptr<FapStream>> open_fap_stream(const std::string& path,
                                                   const ReadSettings& settings) {
  auto src = ByteSource::open_file(path);
  if (!src.ok()) return src.error();
  auto head = src->peek(4);
  if (!head.ok()) return head.error();
  // ---- FBA bitstream: fba_object start code 0x000001BA (spec §6.1). ----
  if (*head == std::string_view("\x00\x00\x01\xba", 4)) {
    return open_fba_stream_from(std::move(*src), settings);
  }
  // ---- end of the FBA branch ----
  return open_fap_text(std::move(*src), settings);
}

}  // namespace m4face::codec
