// CSV exports neutralise formula cells (OWASP CSV injection): text starting
// with '=', '+', '-', '@', a tab or a CR is prefixed with an apostrophe.
#include <gtest/gtest.h>

#include "service/http/api_util.h"

using ltd::http::csv_text_field;

TEST(CsvExportTest, FormulaCellsGetALeadingApostrophe) {
  EXPECT_EQ(csv_text_field("=HYPERLINK(\"http://x\")"), "\"'=HYPERLINK(\"\"http://x\"\")\"");
  EXPECT_EQ(csv_text_field("+1+2"), "'+1+2");
  EXPECT_EQ(csv_text_field("-2+3"), "'-2+3");
  EXPECT_EQ(csv_text_field("@SUM(A1)"), "'@SUM(A1)");
  EXPECT_EQ(csv_text_field("\tcmd"), "'\tcmd");
  EXPECT_EQ(csv_text_field("\rcmd"), "\"'\rcmd\"");  // CR also forces quoting
}

TEST(CsvExportTest, PlainTextIsUnchangedAndQuotedPerRfc4180) {
  EXPECT_EQ(csv_text_field("张三"), "张三");
  EXPECT_EQ(csv_text_field("a=b"), "a=b");  // only the first character matters
  EXPECT_EQ(csv_text_field(""), "");
  EXPECT_EQ(csv_text_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_text_field("say \"hi\""), "\"say \"\"hi\"\"\"");
}
