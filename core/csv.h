// The one CSV reader of the toolkit (corpus manifests, pose logs, result tables). RFC 4180
// fields: quotes enclose commas, line breaks and doubled quotes; LF or CRLF line ends; a UTF-8
// byte order mark is skipped; blank lines are skipped. Numbers are parsed with
// std::from_chars, so a '.' decimal point is read the same under any locale (a pose log read
// under de_DE must not turn 1.5 into 1).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skyear {

struct CsvRecord {
  int line = 0;  // 1-based line of the file where the record starts (for messages)
  std::vector<std::string> fields;
};

struct CsvTable {
  std::string source;  // file name (or what the text came from), for messages
  std::vector<CsvRecord> records;  // in file order, the header (if any) first
  // "<source>:<line>" for messages about a record.
  std::string Where(const CsvRecord& r) const { return source + ":" + std::to_string(r.line); }
};

// Splits `text` into records. Ragged rows are kept as they are (callers check the count and
// name the line). Throws InputError naming `source` and the line for a quote left open, or a
// quote inside an unquoted field.
CsvTable ParseCsv(std::string_view text, const std::string& source);

// ParseCsv of a whole file; throws InputError naming the file if it cannot be read.
CsvTable ReadCsvFile(const std::filesystem::path& file);

// The number in `text` (leading and trailing blanks allowed, an optional '+'), or nullopt if
// the text is not exactly one number. Locale-independent; "nan" and "inf" parse (callers that
// need finite values check).
std::optional<double> ParseCsvNumber(std::string_view text);

// `field` quoted for CSV when it needs to be (commas, quotes, line breaks, outer blanks).
std::string CsvQuote(const std::string& field);

}  // namespace skyear
