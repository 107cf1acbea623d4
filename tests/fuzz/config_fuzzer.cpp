// Fuzzes the YAML configuration path: a config file (and `--set` overrides: lines after a line
// "#--set") into the option structs, the array file it names and a scenario, beside a copy of
// the repository's configs/ so relative references resolve.
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "datasets/data_config.h"
#include "tests/fuzz/fuzz_util.h"

#ifndef SKYEAR_SOURCE_DIR
#error "SKYEAR_SOURCE_DIR must name the source tree (for configs/)"
#endif

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  std::filesystem::copy(std::filesystem::path(SKYEAR_SOURCE_DIR) / "configs", skyear::fuzz::ScratchDir() / "configs",
                        std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  const size_t marker = text.find("\n#--set\n");
  if (marker != std::string::npos) {
    std::istringstream lines(text.substr(marker + 8));
    for (std::string line; std::getline(lines, line) && overrides.size() < 16;) overrides.push_back(line);
    text.resize(marker + 1);
  }
  try {
    const auto path = skyear::fuzz::WriteInput("configs/fuzz.yaml", text);
    const skyear::LoadedConfig c = skyear::LoadConfig(path, overrides);
    const skyear::ScenarioConfig s = c.LoadScenario("desert");
    (void)c.ResolvedYaml(&s);
  } catch (const skyear::Error&) {
  }
  return 0;
}
