// The public header m4face/codec/arith.h compiles on its own (included first, alone).
#include "m4face/codec/arith.h"

#include <gtest/gtest.h>

TEST(FbaHeaders, ArithHIsSelfContained) { SUCCEED(); }
