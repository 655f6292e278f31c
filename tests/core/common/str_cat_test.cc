// The header-only helpers of core/common: message text that shows values exactly and caller text escaped.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem {
namespace {

TEST(StrCat, JoinsTextAndNumbers) {
  EXPECT_EQ(StrCat("slot ", std::string("B2"), ": ", 3, " of ", 4u), "slot B2: 3 of 4");
  EXPECT_EQ(StrCat(), "");
}

TEST(StrCat, ADoubleReadsBackAsTheSameValueAndIsNeverRoundedOntoALimit) {
  EXPECT_EQ(StrCat(0.5), "0.5");
  EXPECT_EQ(StrCat(2.0), "2");
  // Past a limit of 100 by a little: six significant digits would print "100".
  EXPECT_EQ(StrCat(100.0000001), "100.0000001");
  EXPECT_EQ(StrCat(1e308), "1e+308");
  EXPECT_EQ(StrCat(0.1 + 0.2), "0.30000000000000004");
  for (double value : {1.0 / 3.0, 12.345678901234567, -7.25e-9, 6.02214076e23}) {
    EXPECT_EQ(std::stod(StrCat(value)), value);
  }
  EXPECT_EQ(StrCat(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(StrCat(std::nan("")), "nan");
  EXPECT_EQ(StrCat(0.25f), "0.25");
}

TEST(Quoted, EscapesControlCharactersAndQuotesAndCutsLongText) {
  EXPECT_EQ(Quoted("a\"b"), "\"a\\\"b\"");
  const std::string escaped = Quoted("line\nforged");
  EXPECT_EQ(escaped.find('\n'), std::string::npos);
  EXPECT_NE(escaped.find("\\x0a"), std::string::npos);
  EXPECT_LT(Quoted(std::string(10000, 'x')).size(), 1000u);
}

}  // namespace
}  // namespace tandem
