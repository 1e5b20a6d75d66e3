// m4face/codec/fap_text.h compiles on its own (included first, nothing before it).
#include "m4face/codec/fap_text.h"

#include <gtest/gtest.h>

TEST(PublicHeaders, fap_text_h_is_self_contained) { SUCCEED(); }
