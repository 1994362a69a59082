// The strict number and date parsing shared by the CLI and the API.
#include "service/store/text_parse.h"

#include <gtest/gtest.h>

namespace ltd::store {
namespace {

TEST(TextParse, DecimalAcceptsPlainFiniteNumbersOnly) {
  EXPECT_EQ(parse_decimal("0.5"), 0.5);
  EXPECT_EQ(parse_decimal("-3.5"), -3.5);
  EXPECT_EQ(parse_decimal("+2"), 2.0);
  EXPECT_EQ(parse_decimal("1e3"), 1000.0);
  for (const char* bad : {"", "+", "-", "0x10", "0X1p3", "nan", "NaN", "inf", "-infinity", "1e999",
                          "0.5abc", " 1", "1 ", "+-1", "1,5"})
    EXPECT_FALSE(parse_decimal(bad).has_value()) << bad;
}

TEST(TextParse, DateMustExist) {
  EXPECT_EQ(parse_iso_date_ms("1970-01-01"), 0);
  EXPECT_EQ(parse_iso_date_ms("1970-01-02"), 86'400'000);
  EXPECT_EQ(parse_iso_date_ms("2024-02-29"), 1709164800000LL);  // leap year
  EXPECT_EQ(parse_iso_date_ms("2000-02-29"), 951782400000LL);   // divisible by 400
  EXPECT_EQ(parse_iso_date_ms("2016-12-14"), 1481673600000LL);
  for (const char* bad : {"2024-13-01", "2024-00-01", "2024-02-30", "2024-02-31", "2023-02-29",
                          "1900-02-29", "2024-04-31", "2024-01-00", "2024-01-32", "1969-12-31",
                          "2024-1-01", "2024-01-1", "2024/01/01", "2024-01-01x", "yesterday", "",
                          "+024-01-01", "2024-01-01 "})
    EXPECT_FALSE(parse_iso_date_ms(bad).has_value()) << bad;
}

}  // namespace
}  // namespace ltd::store
