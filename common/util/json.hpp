// Writing JSON (reports, summaries, gap.json) in document order. The document is an
// nlohmann::ordered_json built as the caller walks it, so escaping, UTF-8 handling and number output
// are nlohmann's: a double prints in its shortest form that reads back to the same bits (50.031, not
// 50.030999999999999), a NaN or infinity as null. This builder only tracks which container is open,
// which keeps each writer's code in the order of the file it writes.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace demlab {

class JsonWriter {
 public:
  JsonWriter& begin_object() { return open(nlohmann::ordered_json::object()); }
  JsonWriter& end_object() { return close(); }
  JsonWriter& begin_array() { return open(nlohmann::ordered_json::array()); }
  JsonWriter& end_array() { return close(); }
  JsonWriter& key(const std::string& k) {
    key_ = k;
    return *this;
  }
  JsonWriter& value(double v) { return put(v); }
  JsonWriter& value(long long v) { return put(v); }
  JsonWriter& value(int v) { return put(static_cast<long long>(v)); }
  JsonWriter& value(long v) { return put(static_cast<long long>(v)); }
  JsonWriter& value(bool v) { return put(v); }
  JsonWriter& value(const std::string& v) { return put(v); }
  JsonWriter& value(const char* v) { return put(std::string(v)); }
  JsonWriter& null() { return put(nullptr); }
  template <class T>
  JsonWriter& field(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }
  JsonWriter& pretty(bool on) {
    indent_ = on ? 2 : -1;
    return *this;
  }
  // The document so far; containers still open are written as they stand. Invalid UTF-8 in a string
  // is replaced by U+FFFD rather than throwing, since strings come from file names and user text.
  std::string str() const { return root_.dump(indent_, ' ', false, nlohmann::ordered_json::error_handler_t::replace); }
  const nlohmann::ordered_json& document() const { return root_; }

 private:
  // the slot the next value goes to: the document itself, the open array's end, or the open object's key
  nlohmann::ordered_json& slot() {
    if (open_.empty()) return root_;
    nlohmann::ordered_json& top = *open_.back();
    if (top.is_array()) {
      top.push_back(nullptr);
      return top.back();
    }
    return top[key_];
  }
  JsonWriter& put(nlohmann::ordered_json v) {
    slot() = std::move(v);
    return *this;
  }
  // A child's address stays valid while it is open: only the innermost open container grows.
  JsonWriter& open(nlohmann::ordered_json empty) {
    nlohmann::ordered_json& s = slot();
    s = std::move(empty);
    open_.push_back(&s);
    return *this;
  }
  JsonWriter& close() {
    open_.pop_back();
    return *this;
  }
  nlohmann::ordered_json root_;
  std::vector<nlohmann::ordered_json*> open_;
  std::string key_;
  int indent_ = 2;
};

}  // namespace demlab
