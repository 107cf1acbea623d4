// Exception types thrown by the Sky-Ear libraries. Library code throws; only main()
// turns an exception into a message and an exit code.
#pragma once

#include <stdexcept>
#include <string>

namespace skyear {

// Base of every error the toolkit reports to a user.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// A configuration file, key or value is wrong. The message names file, key and expectation.
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error("config error: " + what) {}
};

// An input file (audio, manifest, feature store) is missing, unreadable or malformed.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error("input error: " + what) {}
};

// An output could not be written.
class OutputError : public Error {
 public:
  explicit OutputError(const std::string& what) : Error("output error: " + what) {}
};

// `what` without the leading "config error: " / "input error: " / "output error: ", for
// messages that wrap another error's text.
inline std::string StripErrorKind(const std::string& what) {
  for (const char* kind : {"config error: ", "input error: ", "output error: "})
    if (what.rfind(kind, 0) == 0) return what.substr(std::string(kind).size());
  return what;
}

}  // namespace skyear
