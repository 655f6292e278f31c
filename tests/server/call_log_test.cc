#include "server/call_log.h"

#include <gtest/gtest.h>

#include <string>

namespace tandem::server {
namespace {

TEST(JsonEscaped, EscapesQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(JsonEscaped("a\"b\\c", 100), "a\\\"b\\\\c");
  EXPECT_EQ(JsonEscaped("line\nforged\r\t", 100), "line\\u000aforged\\u000d\\u0009");
  EXPECT_EQ(JsonEscaped(std::string("nul\0x", 5), 100), "nul\\u0000x");
}

TEST(JsonEscaped, KeepsValidUtf8AndReplacesInvalidBytes) {
  EXPECT_EQ(JsonEscaped("10 \xc2\xb1 2 s", 100), "10 \xc2\xb1 2 s");       // U+00B1
  EXPECT_EQ(JsonEscaped("\xe2\x82\xac", 100), "\xe2\x82\xac");             // U+20AC
  EXPECT_EQ(JsonEscaped("\xf0\x9f\xa4\x96", 100), "\xf0\x9f\xa4\x96");     // U+1F916
  EXPECT_EQ(JsonEscaped("\xff", 100), "\\ufffd");
  EXPECT_EQ(JsonEscaped("\xc0\xaf", 100), "\\ufffd\\ufffd");               // overlong '/'
  EXPECT_EQ(JsonEscaped("\xed\xa0\x80", 100), "\\ufffd\\ufffd\\ufffd");    // a surrogate
  EXPECT_EQ(JsonEscaped("\xe2\x82", 100), "\\ufffd\\ufffd");               // cut short
}

TEST(JsonEscaped, KeepsAtMostThePrefixAndSaysHowLongTheTextWas) {
  const std::string long_text(5000, 'x');
  EXPECT_EQ(JsonEscaped(long_text, 10), "xxxxxxxxxx...(5000 bytes)");
  // A multi-byte character cut by the limit is not passed on half.
  EXPECT_EQ(JsonEscaped("ab\xe2\x82\xac", 3), "ab\\ufffd...(5 bytes)");
}

TEST(ParseLogFormat, KnowsTextAndJsonOnly) {
  LogFormat format = LogFormat::kText;
  EXPECT_TRUE(ParseLogFormat("json", &format));
  EXPECT_EQ(format, LogFormat::kJson);
  EXPECT_TRUE(ParseLogFormat("text", &format));
  EXPECT_EQ(format, LogFormat::kText);
  EXPECT_FALSE(ParseLogFormat("xml", &format));
}

}  // namespace
}  // namespace tandem::server
