#include "util/json_read.hpp"

#include <cstdlib>

#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab {

namespace {

class Parser {
 public:
  Parser(const std::string& t, const std::string& where) : t_(t), where_(where) {}

  JsonValue document() {
    JsonValue v = value(0);
    skip();
    if (p_ != t_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    int line = 1;
    for (std::size_t i = 0; i < p_ && i < t_.size(); ++i) line += t_[i] == '\n';
    throw InputError(where_ + ":" + std::to_string(line) + ": invalid JSON: " + what);
  }
  void skip() {
    while (p_ < t_.size() && (t_[p_] == ' ' || t_[p_] == '\n' || t_[p_] == '\r' || t_[p_] == '\t')) ++p_;
  }
  bool eat(char c) {
    skip();
    if (p_ < t_.size() && t_[p_] == c) {
      ++p_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) fail(std::string("expected '") + c + "'");
  }
  bool word(const char* w) {
    std::size_t n = 0;
    while (w[n]) ++n;
    if (t_.compare(p_, n, w) == 0) {
      p_ += n;
      return true;
    }
    return false;
  }

  std::string str() {
    expect('"');
    std::string out;
    while (p_ < t_.size() && t_[p_] != '"') {
      char c = t_[p_++];
      if (c == '\\') {
        if (p_ >= t_.size()) fail("unterminated string");
        const char e = t_[p_++];
        switch (e) {
          case 'n': c = '\n'; break;
          case 't': c = '\t'; break;
          case 'r': c = '\r'; break;
          case 'b': c = '\b'; break;
          case 'f': c = '\f'; break;
          case 'u': {
            if (p_ + 4 > t_.size()) fail("bad \\u escape");
            const long code = std::strtol(t_.substr(p_, 4).c_str(), nullptr, 16);
            p_ += 4;
            if (code < 0x80) {
              c = static_cast<char>(code);
            } else {  // UTF-8 for the basic plane (surrogate pairs are not expected in our files)
              if (code < 0x800) {
                out += static_cast<char>(0xC0 | (code >> 6));
              } else {
                out += static_cast<char>(0xE0 | (code >> 12));
                out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
              }
              c = static_cast<char>(0x80 | (code & 0x3F));
            }
            break;
          }
          default: c = e;
        }
      }
      out += c;
    }
    if (p_ >= t_.size()) fail("unterminated string");
    ++p_;
    return out;
  }

  JsonValue value(int depth) {
    if (depth > 200) fail("nested too deeply");
    skip();
    if (p_ >= t_.size()) fail("unexpected end of file");
    JsonValue v;
    const char c = t_[p_];
    if (c == '{') {
      ++p_;
      v.kind = JsonValue::Kind::kObject;
      if (eat('}')) return v;
      do {
        skip();
        std::string k = str();
        expect(':');
        v.keys.push_back(std::move(k));
        v.values.push_back(value(depth + 1));
      } while (eat(','));
      expect('}');
    } else if (c == '[') {
      ++p_;
      v.kind = JsonValue::Kind::kArray;
      if (eat(']')) return v;
      do v.items.push_back(value(depth + 1));
      while (eat(','));
      expect(']');
    } else if (c == '"') {
      v.kind = JsonValue::Kind::kString;
      v.string = str();
    } else if (word("true")) {
      v.kind = JsonValue::Kind::kBool;
      v.boolean = true;
    } else if (word("false")) {
      v.kind = JsonValue::Kind::kBool;
    } else if (word("null")) {
      v.kind = JsonValue::Kind::kNull;
    } else {
      const char* b = t_.c_str() + p_;
      char* e = nullptr;
      v.number = std::strtod(b, &e);
      if (e == b) fail(std::string("unexpected character '") + c + "'");
      p_ += static_cast<std::size_t>(e - b);
      v.kind = JsonValue::Kind::kNumber;
    }
    return v;
  }

  const std::string& t_;
  std::string where_;
  std::size_t p_ = 0;
};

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

JsonValue parse_json(const std::string& text, const std::string& where) { return Parser(text, where).document(); }

JsonValue read_json_file(const std::string& path) { return parse_json(read_file(path), path); }

}  // namespace demlab
