// Private to codec/: the FBA branch of open_fap_stream (stream.cpp).
#pragma once

#include <memory>

#include "byte_source.h"
#include "m4face/codec/stream.h"

namespace m4face::codec {

// The FapStream over an FBA bitstream `source` has sniffed (nothing consumed). A regular
// file is re-opened by name and read in chunks; stdin and other inputs that can be read
// only once (FIFOs, devices) are read through `source`'s line reader (a run of more than
// 4 MiB without a 0x0A byte is then kLimitExceeded).
Result<std::unique_ptr<FapStream>> open_fba_stream_from(ByteSource source,
                                                        const ReadSettings& settings);

}  // namespace m4face::codec
