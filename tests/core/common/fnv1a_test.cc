// The portable hash gives the published FNV-1a 64-bit values, whatever the platform.

#include "core/common/fnv1a.h"

#include <gtest/gtest.h>

namespace tandem {
namespace {

TEST(Fnv1a, GivesThePublishedValues) {
  EXPECT_EQ(Fnv1a().value(), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a().Add("a").value(), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a().Add("foobar").value(), 0x85944171f73967e8ULL);
  // Added in parts, the stream is the same.
  EXPECT_EQ(Fnv1a().Add("foo").Add("bar").value(), Fnv1a().Add("foobar").value());
  EXPECT_NE(Fnv1a().Add("ab").AddByte(0xff).Add("c").value(), Fnv1a().Add("a").AddByte(0xff).Add("bc").value());
}

}  // namespace
}  // namespace tandem
