// Fuzzes core/csv: any bytes are records or an InputError; numbers parse or are refused.
#include <string_view>

#include "core/csv.h"
#include "core/error.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const skyear::CsvTable t = skyear::ParseCsv(text, "fuzz.csv");
    for (const auto& r : t.records)
      for (const auto& f : r.fields) {
        (void)skyear::ParseCsvNumber(f);
        // What CsvQuote writes must read back as the same field.
        const skyear::CsvTable back = skyear::ParseCsv(skyear::CsvQuote(f) + ",x\n", "quoted");
        if (!f.empty() && (back.records.size() != 1 || back.records[0].fields[0] != f)) __builtin_trap();
      }
  } catch (const skyear::Error&) {
  }
  return 0;
}
