#include "solver/io/json_writer.hpp"

#include <stdexcept>

namespace ordinate::io {

JsonWriter::Json& JsonWriter::place(Json v) {
  if (open_.empty()) {
    document_ = std::move(v);
    return document_;
  }
  Json& container = *open_.back();
  if (container.is_object()) {
    if (!has_key_) throw std::logic_error("JsonWriter: a value in an object needs a key");
    has_key_ = false;
    Json& slot = container[key_];
    slot = std::move(v);
    return slot;
  }
  container.push_back(std::move(v));
  return container.back();
}

JsonWriter& JsonWriter::begin_object() {
  open_.push_back(&place(Json::object()));
  return *this;
}

JsonWriter& JsonWriter::begin_array() {
  open_.push_back(&place(Json::array()));
  return *this;
}

JsonWriter& JsonWriter::end_object() {
  close();
  return *this;
}

JsonWriter& JsonWriter::end_array() {
  close();
  return *this;
}

void JsonWriter::close() {
  open_.pop_back();
  if (open_.empty()) out_ << document_.dump(2);
}

JsonWriter& JsonWriter::key(std::string_view k) {
  key_ = std::string(k);
  has_key_ = true;
  return *this;
}

nlohmann::json parse_json(const std::string& text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

}  // namespace ordinate::io
