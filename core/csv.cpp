// The toolkit's CSV reader (see csv.h).
#include "core/csv.h"

#include <charconv>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace skyear {

CsvTable ParseCsv(std::string_view text, const std::string& source) {
  CsvTable table;
  table.source = source;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  int line = 1;
  size_t i = 0;
  while (i < text.size()) {
    CsvRecord record;
    record.line = line;
    std::string field;
    bool quoted_field = false;  // the current field was quoted (so "" is a real empty field)
    bool record_has_content = false;
    for (;;) {
      if (i >= text.size()) break;
      const char c = text[i];
      if (c == '"' && field.empty() && !quoted_field) {
        // A quoted field: runs to the closing quote, across commas and line breaks.
        quoted_field = record_has_content = true;
        const int opened = line;
        ++i;
        for (;;) {
          if (i >= text.size())
            throw InputError(source + ":" + std::to_string(opened) + ": a quoted field is never closed");
          if (text[i] == '"') {
            if (i + 1 < text.size() && text[i + 1] == '"') {
              field += '"';
              i += 2;
              continue;
            }
            ++i;
            break;
          }
          if (text[i] == '\n') ++line;
          field += text[i++];
        }
        // After the closing quote only a separator or the end of the record may follow.
        if (i < text.size() && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') &&
            !(text[i] == '\r' && i + 1 == text.size()))
          throw InputError(source + ":" + std::to_string(line) + ": text after a closing quote (expected ',' or the end of the line)");
        continue;
      }
      if (c == ',') {
        record.fields.push_back(std::move(field));
        field.clear();
        quoted_field = false;
        record_has_content = true;
        ++i;
        continue;
      }
      if (c == '\n' || (c == '\r' && (i + 1 == text.size() || text[i + 1] == '\n'))) {
        i += c == '\r' && i + 1 < text.size() ? 2 : 1;
        ++line;
        break;
      }
      if (c == '"')
        throw InputError(source + ":" + std::to_string(line) + ": a quote inside an unquoted field (quote the whole field and double the quote)");
      field += c;
      record_has_content = true;
      ++i;
    }
    if (!record_has_content && field.empty()) continue;  // a blank line
    record.fields.push_back(std::move(field));
    table.records.push_back(std::move(record));
  }
  return table;
}

CsvTable ReadCsvFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(file.string() + ": read error");
  return ParseCsv(ss.str(), file.string());
}

std::optional<double> ParseCsvNumber(std::string_view text) {
  auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!text.empty() && blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && blank(text.back())) text.remove_suffix(1);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty() || text.front() == '+') return std::nullopt;
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range) return std::nullopt;
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::string CsvQuote(const std::string& field) {
  const bool outer_blank = !field.empty() && (field.front() == ' ' || field.back() == ' ');
  const bool bom = field.rfind("\xEF\xBB\xBF", 0) == 0;  // would be taken for the file's byte order mark
  if (field.find_first_of(",\"\r\n") == std::string::npos && !outer_blank && !bom) return field;
  std::string out = "\"";
  for (char c : field) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace skyear
