// Reading JSON: demlab's own files (summary.json, run_state.json, manifest.json, gap.json) and user
// observation files. nlohmann parses; the result is a read-only tree with the dotted-path look-ups
// the readers use ("failure.load_before_kPa"). Errors are InputErrors that name the file and the line.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace demlab {

class JsonValue {
 public:
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };
  Kind kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> items;                          // kArray
  std::vector<std::string> keys;                         // kObject, in file order ...
  std::vector<JsonValue> values;                         // ... and their values (a vector of pairs of an
                                                         // incomplete type does not compile with clang)

  bool is_null() const { return kind == Kind::kNull; }
  bool is_number() const { return kind == Kind::kNumber; }
  bool is_object() const { return kind == Kind::kObject; }
  bool is_array() const { return kind == Kind::kArray; }
  // The member `key` of an object, or null when absent (or when this is not an object).
  const JsonValue* find(const std::string& key) const;
  // Path lookup, "failure.load_before_kPa"; null when any part is missing.
  const JsonValue* at(const std::string& dotted) const;
  double number_or(const std::string& dotted, double fallback) const;
  bool bool_or(const std::string& dotted, bool fallback) const;
  std::string string_or(const std::string& dotted, const std::string& fallback) const;
};

// Parses `text`; `where` (a file name) is used in error messages. Throws InputError.
JsonValue parse_json(const std::string& text, const std::string& where);
// Reads and parses a file. Throws InputError when it cannot be read or parsed.
JsonValue read_json_file(const std::string& path);

}  // namespace demlab
