// Tests for core/csv: RFC 4180 quoting (commas, doubled quotes, line breaks inside quotes),
// CRLF and LF, a byte order mark, blank lines, ragged rows kept for the caller, malformed
// quoting refused with the line named, and numbers read the same under a comma-decimal locale.
#include "core/csv.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;
using Fields = std::vector<std::string>;

TEST(CsvTest, QuotedFieldsHoldCommasQuotesAndLineBreaks) {
  const CsvTable t = ParseCsv("a,b,c\n\"x, y\",\"say \"\"hi\"\"\",\"two\nlines\"\nlast,,\n", "t.csv");
  ASSERT_EQ(t.records.size(), 3u);
  EXPECT_EQ(t.records[0].fields, (Fields{"a", "b", "c"}));
  EXPECT_EQ(t.records[1].fields, (Fields{"x, y", "say \"hi\"", "two\nlines"}));
  EXPECT_EQ(t.records[2].fields, (Fields{"last", "", ""}));
  // The record after a quoted line break starts on the file's real line.
  EXPECT_EQ(t.records[2].line, 4);
  EXPECT_EQ(t.Where(t.records[2]), "t.csv:4");
}

TEST(CsvTest, CrlfBomBlankLinesAndNoFinalNewline) {
  const CsvTable t = ParseCsv("\xEF\xBB\xBFh1,h2\r\n\r\n1,2\r\n\n\"q\",\"\"\r\n3,4", "t.csv");
  ASSERT_EQ(t.records.size(), 4u);
  EXPECT_EQ(t.records[0].fields, (Fields{"h1", "h2"}));  // the BOM is not part of the first name
  EXPECT_EQ(t.records[1].fields, (Fields{"1", "2"}));
  EXPECT_EQ(t.records[1].line, 3);
  EXPECT_EQ(t.records[2].fields, (Fields{"q", ""}));
  EXPECT_EQ(t.records[3].fields, (Fields{"3", "4"}));
  EXPECT_EQ(t.records[3].line, 6);
}

TEST(CsvTest, RaggedRowsAreKeptForTheCallerToName) {
  const CsvTable t = ParseCsv("a,b,c\n1\n1,2,3,4\n", "t.csv");
  ASSERT_EQ(t.records.size(), 3u);
  EXPECT_EQ(t.records[1].fields.size(), 1u);
  EXPECT_EQ(t.records[2].fields.size(), 4u);
}

TEST(CsvTest, MalformedQuotingNamesTheLine) {
  ExpectThrowNaming<InputError>([] { ParseCsv("a,b\n1,\"open\n2,3\n", "t.csv"); }, {"t.csv:2", "never closed"});
  ExpectThrowNaming<InputError>([] { ParseCsv("a,b\n\"x\"y,2\n", "t.csv"); }, {"t.csv:2", "after a closing quote"});
  ExpectThrowNaming<InputError>([] { ParseCsv("a,b\n1,x\"y\n", "t.csv"); }, {"t.csv:2", "quote inside an unquoted field"});
}

TEST(CsvTest, NumbersAreWholeFieldsOnly) {
  EXPECT_EQ(ParseCsvNumber("1.5"), 1.5);
  EXPECT_EQ(ParseCsvNumber("  -2.25e3 "), -2250.0);
  EXPECT_EQ(ParseCsvNumber("+7"), 7.0);
  EXPECT_TRUE(std::isnan(*ParseCsvNumber("nan")));
  EXPECT_TRUE(std::isinf(*ParseCsvNumber("inf")));
  for (const char* bad : {"", " ", "1,5", "1.5x", "0x10", "++1", "1 2", "1e999", "abc"})
    EXPECT_FALSE(ParseCsvNumber(bad).has_value()) << "'" << bad << "'";
}

// strtod under de_DE reads "1.5" as 1 (and stops at the '.'); the reader must not.
TEST(CsvTest, NumbersIgnoreACommaDecimalLocale) {
  test::ScopedCommaDecimalLocale locale;
  if (!locale.available()) GTEST_SKIP() << "no comma-decimal locale (install Debian's locales for localedef)";
  EXPECT_EQ(std::strtod("1.5", nullptr), 1.0) << "the locale is really in effect";
  EXPECT_EQ(ParseCsvNumber("1.5"), 1.5);
  EXPECT_EQ(ParseCsvNumber("-0.125"), -0.125);
  EXPECT_FALSE(ParseCsvNumber("1,5").has_value());
}

TEST(CsvTest, QuoteRoundTrips) {
  const Fields fields = {"plain", "a,b", "say \"x\"", "line\nbreak", " padded ", ""};
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + CsvQuote(fields[i]);
  const CsvTable t = ParseCsv(line + "\n", "q");
  ASSERT_EQ(t.records.size(), 1u);
  EXPECT_EQ(t.records[0].fields, fields);
}

}  // namespace
}  // namespace skyear
