// YAML option reading, writing and overrides (see options.h).
#include "core/options.h"

#include <map>
#include <mutex>
#include <sstream>

#include "core/files.h"

namespace skyear {

namespace {

// The `--set` assignments applied in this process, by key path and value, so that a bad value
// or an unknown key that came from the command line is blamed on the `--set` the user typed,
// not on line 1 of the config file (a value parsed on its own has no line in the file). Held as
// text: holding the YAML value nodes kept every config tree they had been assigned into alive
// (yaml-cpp merges the documents' memory; 21 KB a load, found by config_fuzzer's RSS).
struct AppliedOverride {
  std::string path, value, assignment;
};
std::mutex g_override_mutex;
std::vector<AppliedOverride>& Overrides() {
  static std::vector<AppliedOverride> overrides;
  return overrides;
}

std::string Flow(const YAML::Node& node) {
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

// The assignment that put `value` at `path`, or "" when the file did.
std::string OverrideFor(const std::string& path, const YAML::Node& value) {
  std::lock_guard<std::mutex> lock(g_override_mutex);
  if (Overrides().empty()) return std::string();
  const std::string text = Flow(value);
  for (auto it = Overrides().rbegin(); it != Overrides().rend(); ++it)
    if (it->path == path && it->value == text) return it->assignment;
  return std::string();
}

}  // namespace

void YamlOptionReader::CheckNoUnknownKeys() const {
  std::string unknown;
  for (const auto& kv : node_) {
    // A complex key (`? [a, b]` or `? {x: 1}`) is valid YAML but no option's name; as<string>
    // threw yaml-cpp's BadConversion, which nothing caught (found by tests/fuzz/config_fuzzer).
    if (!kv.first.IsScalar())
      throw ConfigError(source_ + ":" + std::to_string(kv.first.Mark().line + 1) + ": " +
                        (prefix_.empty() ? std::string("top level") : prefix_) + ": a key that is not a plain name");
    const std::string key = kv.first.Scalar();
    if (!used_.count(key)) {
      const std::string from_set = OverrideFor(prefix_.empty() ? key : prefix_ + "." + key, kv.second);
      if (!from_set.empty()) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        throw ConfigError("--set '" + from_set + "': unknown key " + (prefix_.empty() ? key : prefix_ + "." + key) +
                          "; expected one of: " + known);
      }
      if (!unknown.empty()) unknown += ", ";
      unknown += (prefix_.empty() ? key : prefix_ + "." + key) + " (line " +
                 std::to_string(kv.first.Mark().line + 1) + ")";
    }
  }
  if (!unknown.empty()) {
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(source_ + ": unknown key " + unknown + "; expected one of: " + known);
  }
}

void YamlOptionReader::Fail(const YAML::Node& child, const char* key, const char* expected) const {
  YAML::Emitter e;
  e << YAML::Flow << child;
  const std::string from_set = OverrideFor(Path(key), child);
  if (!from_set.empty())
    throw ConfigError("--set '" + from_set + "': " + Path(key) + ": expected " + expected + ", got '" + e.c_str() + "'");
  const std::string line = child.Mark().line >= 0 ? ":" + std::to_string(child.Mark().line + 1) : "";
  throw ConfigError(source_ + line + ": " + Path(key) + ": expected " + expected + ", got '" + e.c_str() + "'");
}

std::string YamlToString(const YAML::Node& node) {
  YAML::Emitter e;
  e << YAML::Block << node;
  return std::string(e.c_str()) + "\n";
}

namespace {

// yaml-cpp keeps both entries of a repeated key and finds the first, so `n_mels: 64` then
// `n_mels: 32` silently meant 64. Every mapping is checked; the walk is bounded because aliases
// can make a small file a huge tree (a "billion laughs").
void CheckNoDuplicateKeys(const YAML::Node& node, const std::string& source, int depth, size_t* visited) {
  constexpr int kMaxDepth = 64;
  constexpr size_t kMaxNodes = 1'000'000;
  if (++*visited > kMaxNodes)
    throw ConfigError(source + ": more than " + std::to_string(kMaxNodes) + " YAML nodes (aliases expanding?); expected a config file");
  if (depth > kMaxDepth)
    throw ConfigError(source + ":" + std::to_string(node.Mark().line + 1) + ": YAML nested deeper than " +
                      std::to_string(kMaxDepth) + " levels");
  if (node.IsMap()) {
    std::map<std::string, int> first_line;
    for (const auto& kv : node) {
      if (kv.first.IsScalar()) {
        const std::string key = kv.first.Scalar();
        const int line = kv.first.Mark().line + 1;
        const auto [it, fresh] = first_line.emplace(key, line);
        if (!fresh)
          throw ConfigError(source + ":" + std::to_string(line) + ": duplicate key '" + key + "' (first at line " +
                            std::to_string(it->second) + ")");
      }
      CheckNoDuplicateKeys(kv.second, source, depth + 1, visited);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) CheckNoDuplicateKeys(item, source, depth + 1, visited);
  }
}

}  // namespace

YAML::Node LoadYamlText(const std::string& text, const std::string& source) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsDefined() || root.IsNull()) return YAML::Node(YAML::NodeType::Map);
    size_t visited = 0;
    CheckNoDuplicateKeys(root, source, 0, &visited);
    return root;
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": YAML error: " + e.msg);
  }
}

YAML::Node LoadYamlFile(const std::filesystem::path& path) { return LoadYamlText(ReadTextFile(path), path.string()); }

void ApplyOverride(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set '" + assignment + "': expected section.key=value");
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  // An empty value parsed as YAML null, which every reader treats as "absent": the option
  // silently kept its default.
  if (value.find_first_not_of(" \t") == std::string::npos)
    throw ConfigError("--set '" + assignment + "': empty value; expected a value after '=' (write '' for an empty string)");
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw ConfigError("--set '" + assignment + "': empty key in '" + path + "'");
    parts.push_back(part);
  }
  // Sections are mappings all the way down; yaml-cpp throws BadSubscript (not one of ours)
  // when asked to index a file whose top level is a scalar or a list.
  if (!root.IsMap())
    throw ConfigError("--set '" + assignment + "': the config file's top level is not a mapping of sections");
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set '" + assignment + "': cannot parse value: " + e.msg);
  }
  // yaml-cpp nodes are handles: walk with reset() so assignment never aliases parent maps.
  YAML::Node node = root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = node[parts[i]];
    if (next.IsDefined() && !next.IsNull() && !next.IsMap())
      throw ConfigError("--set '" + assignment + "': '" + parts[i] + "' is not a section");
    if (!next.IsDefined() || next.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = node[parts[i]];
    }
    node.reset(next);
  }
  node[parts.back()] = parsed;
  const std::string text = Flow(parsed);
  std::lock_guard<std::mutex> lock(g_override_mutex);
  if (Overrides().size() >= 256) Overrides().erase(Overrides().begin());
  Overrides().push_back({path, text, assignment});
}

void RequirePositive(double value, const std::string& key) {
  if (!(value > 0)) throw ConfigError(key + ": expected a positive value, got " + std::to_string(value));
}

void RequireOneOf(const std::string& value, const std::vector<std::string>& allowed, const std::string& key) {
  for (const auto& a : allowed)
    if (value == a) return;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
  throw ConfigError(key + ": expected " + list + ", got '" + value + "'");
}

}  // namespace skyear
