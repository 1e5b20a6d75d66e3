// m4face/codec/interpolate.h compiles on its own (included first, nothing before it).
#include "m4face/codec/interpolate.h"

#include <gtest/gtest.h>

TEST(PublicHeaders, interpolate_h_is_self_contained) { SUCCEED(); }
