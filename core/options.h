// Typed option structs filled from YAML. Each struct lists its fields once, in a
//   template <class V> void Visit(V& v) { v("n_fft", n_fft); v("mel", mel); }
// member, and gets from it: reading from YAML (unknown keys and wrong types are errors that
// name the file, line and key), writing back to YAML (the printable resolved form), and
// command-line overrides (`--set section.key=value`). Structs also have Validate(), which
// throws ConfigError naming the key and the expectation.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.h"

namespace skyear {

class YamlOptionReader;

template <class T, class = void>
struct HasVisit : std::false_type {};
template <class T>
struct HasVisit<T, std::void_t<decltype(std::declval<T&>().Visit(std::declval<YamlOptionReader&>()))>>
    : std::true_type {};

template <class T>
const char* YamlTypeName() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  else if constexpr (std::is_integral_v<T>) return "an integer";
  else if constexpr (std::is_floating_point_v<T>) return "a number";
  else if constexpr (std::is_same_v<T, std::string>) return "a string";
  else return "a list";
}

// Reads one YAML mapping into an options struct, remembering which keys were used.
class YamlOptionReader {
 public:
  YamlOptionReader(YAML::Node node, std::string source, std::string prefix)
      : node_(std::move(node)), source_(std::move(source)), prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const char* key, T& value) {
    used_.insert(key);
    const YAML::Node& map = node_;
    const YAML::Node child = map[key];
    if (!child.IsDefined() || child.IsNull()) return;
    if constexpr (HasVisit<T>::value) {
      if (!child.IsMap()) Fail(child, key, "a mapping of options");
      YamlOptionReader sub(child, source_, Path(key));
      value.Visit(sub);
      sub.CheckNoUnknownKeys();
    } else {
      try {
        value = child.as<T>();
      } catch (const YAML::Exception&) {
        Fail(child, key, YamlTypeName<T>());
      }
    }
  }

  // Accepts `key` without reading it (a section that another stage reads).
  void Ignore(const std::string& key) { used_.insert(key); }

  // Throws ConfigError naming every key of the mapping that no field claimed.
  void CheckNoUnknownKeys() const;

 private:
  std::string Path(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  [[noreturn]] void Fail(const YAML::Node& child, const char* key, const char* expected) const;

  YAML::Node node_;
  std::string source_;
  std::string prefix_;
  std::set<std::string> used_;
};

// Writes an options struct as a YAML mapping.
class YamlOptionWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    if constexpr (HasVisit<T>::value) {
      YamlOptionWriter sub;
      const_cast<T&>(value).Visit(sub);
      node_[key] = sub.node_;
    } else {
      node_[key] = value;
    }
  }
  YAML::Node node() const { return node_; }

 private:
  YAML::Node node_{YAML::NodeType::Map};
};

// Fills `options` (keeping defaults for absent keys) from `node`; `source` names the file.
template <class T>
void ReadOptions(const YAML::Node& node, const std::string& source, T& options, const std::string& prefix = "") {
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap()) throw ConfigError(source + ": expected a mapping of options at the top level");
  YamlOptionReader reader(node, source, prefix);
  options.Visit(reader);
  reader.CheckNoUnknownKeys();
}

template <class T>
YAML::Node OptionsToYaml(const T& options) {
  YamlOptionWriter writer;
  const_cast<T&>(options).Visit(writer);
  return writer.node();
}

// Block-style YAML text of a node (the printable resolved form).
std::string YamlToString(const YAML::Node& node);

template <class T>
std::string OptionsToString(const T& options) {
  return YamlToString(OptionsToYaml(options));
}

// Parses a YAML file; throws ConfigError with the file and line on a syntax error and
// InputError when the file cannot be read.
YAML::Node LoadYamlFile(const std::filesystem::path& path);
// The same for text read elsewhere (`source` names it in messages). Both refuse duplicate
// keys in any mapping, naming both lines, and trees nested or aliased beyond reason.
YAML::Node LoadYamlText(const std::string& text, const std::string& source);

// Applies "a.b.c=value" to `root` (value parsed as YAML). Unknown keys are caught later,
// when the options are read.
void ApplyOverride(YAML::Node& root, const std::string& assignment);

// Loads a YAML options file, applies overrides, fills and validates `options`.
template <class T>
T LoadOptionsFile(const std::filesystem::path& path, const std::vector<std::string>& overrides = {}) {
  YAML::Node root = LoadYamlFile(path);
  for (const auto& o : overrides) ApplyOverride(root, o);
  T options;
  ReadOptions(root, path.string(), options);
  options.Validate();
  return options;
}

// Helpers for Validate() implementations.
void RequirePositive(double value, const std::string& key);
void RequireOneOf(const std::string& value, const std::vector<std::string>& allowed, const std::string& key);

}  // namespace skyear
