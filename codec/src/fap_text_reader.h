// Private to codec/: the .fap text reader over an already opened ByteSource, so that
// open_fap_stream() can sniff the first bytes and hand the same source on.
#pragma once

#include <memory>

#include "byte_source.h"
#include "m4face/codec/stream.h"

namespace m4face::codec {

Result<std::unique_ptr<FapStream>> open_fap_text(ByteSource source, const ReadSettings& settings);

}  // namespace m4face::codec
