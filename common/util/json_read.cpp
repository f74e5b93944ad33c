#include "util/json_read.hpp"

#include <nlohmann/json.hpp>

#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab {

namespace {

JsonValue convert(const nlohmann::ordered_json& j) {
  JsonValue v;
  switch (j.type()) {
    case nlohmann::ordered_json::value_t::null:
    case nlohmann::ordered_json::value_t::discarded: v.kind = JsonValue::Kind::kNull; break;
    case nlohmann::ordered_json::value_t::boolean:
      v.kind = JsonValue::Kind::kBool;
      v.boolean = j.get<bool>();
      break;
    case nlohmann::ordered_json::value_t::number_integer:
    case nlohmann::ordered_json::value_t::number_unsigned:
    case nlohmann::ordered_json::value_t::number_float:
      v.kind = JsonValue::Kind::kNumber;
      v.number = j.get<double>();
      break;
    case nlohmann::ordered_json::value_t::string:
      v.kind = JsonValue::Kind::kString;
      v.string = j.get<std::string>();
      break;
    case nlohmann::ordered_json::value_t::array:
      v.kind = JsonValue::Kind::kArray;
      v.items.reserve(j.size());
      for (const auto& e : j) v.items.push_back(convert(e));
      break;
    case nlohmann::ordered_json::value_t::object:
      v.kind = JsonValue::Kind::kObject;
      for (const auto& [k, e] : j.items()) {
        v.keys.push_back(k);
        v.values.push_back(convert(e));
      }
      break;
    case nlohmann::ordered_json::value_t::binary: v.kind = JsonValue::Kind::kNull; break;
  }
  return v;
}

}  // namespace

const JsonValue* JsonValue::find(const std::string& key) const {
  if (kind != Kind::kObject) return nullptr;
  for (std::size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return &values[i];
  return nullptr;
}

const JsonValue* JsonValue::at(const std::string& dotted) const {
  const JsonValue* v = this;
  std::size_t a = 0;
  while (v && a <= dotted.size()) {
    const auto b = dotted.find('.', a);
    v = v->find(dotted.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return v;
}

double JsonValue::number_or(const std::string& dotted, double fallback) const {
  const JsonValue* v = at(dotted);
  return v && v->kind == Kind::kNumber ? v->number : fallback;
}
bool JsonValue::bool_or(const std::string& dotted, bool fallback) const {
  const JsonValue* v = at(dotted);
  return v && v->kind == Kind::kBool ? v->boolean : fallback;
}
std::string JsonValue::string_or(const std::string& dotted, const std::string& fallback) const {
  const JsonValue* v = at(dotted);
  return v && v->kind == Kind::kString ? v->string : fallback;
}

JsonValue parse_json(const std::string& text, const std::string& where) {
  try {
    return convert(nlohmann::ordered_json::parse(text));
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based offset of the byte that broke the parse: report its line
    int line = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    std::string what = e.what();
    if (what.find("expected end of input") != std::string::npos) what = "unexpected text after the JSON value (" + what + ")";
    throw InputError(where + ":" + std::to_string(line) + ": invalid JSON: " + what);
  }
}

JsonValue read_json_file(const std::string& path) { return parse_json(read_file(path), path); }

}  // namespace demlab
