// The public header m4face/codec/fba.h compiles on its own (included first, alone).
#include "m4face/codec/fba.h"

#include <gtest/gtest.h>

TEST(FbaHeaders, FbaHIsSelfContained) { SUCCEED(); }
