#pragma once
// Writes JSON (summary.json, study.json, the target-error records) through nlohmann-json:
// the writers describe the document in order, object by object, and the document is
// serialized with two-space indentation when its outermost container closes. Keys keep
// the order they were written in; non-finite numbers become null, as JSON requires.

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace ordinate::io {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out) : out_(out) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(std::string_view k);
  JsonWriter& value(double v) { return add(v); }
  JsonWriter& value(long long v) { return add(v); }
  JsonWriter& value(std::size_t v) { return add(v); }
  JsonWriter& value(int v) { return add(v); }
  JsonWriter& value(bool v) { return add(v); }
  JsonWriter& value(std::string_view v) { return add(std::string(v)); }
  JsonWriter& value(const char* v) { return add(std::string(v)); }
  JsonWriter& value(const std::vector<double>& v) { return add(v); }
  template <class T>
  JsonWriter& field(std::string_view k, const T& v) {
    key(k);
    return value(v);
  }

 private:
  using Json = nlohmann::ordered_json;
  /// Puts `v` into the open container (under the pending key in an object) and returns
  /// where it went.
  Json& place(Json v);
  template <class T>
  JsonWriter& add(const T& v) {
    place(Json(v));
    return *this;
  }
  void close();
  std::ostream& out_;
  Json document_;
  std::vector<Json*> open_;  // the containers begun and not yet ended, outermost first
  std::string key_;
  bool has_key_ = false;
};

/// The document in `text` (a summary.json, say), or a discarded value where it is not JSON.
nlohmann::json parse_json(const std::string& text);

}  // namespace ordinate::io
