// The public header m4face/codec/bit_reader.h compiles on its own (included first, alone).
#include "m4face/codec/bit_reader.h"

#include <gtest/gtest.h>

TEST(FbaHeaders, BitReaderHIsSelfContained) { SUCCEED(); }
