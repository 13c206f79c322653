// A minimal streaming JSON writer for machine-readable tool output
// (--json, --summary-json, perturbations.json). Non-finite doubles and empty
// optionals are written as null.
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace slamdb {

class JsonWriter {
 public:
  // `indent` > 0 pretty-prints with that many spaces per level.
  explicit JsonWriter(int indent = 2) : indent_(indent) {}

  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  // Inside an object: the key of the next value.
  JsonWriter& Key(std::string_view key);

  JsonWriter& Null();
  JsonWriter& Value(bool v);
  JsonWriter& Value(int v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(long v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(long long v);
  JsonWriter& Value(unsigned v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(unsigned long v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(unsigned long long v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(double v);
  JsonWriter& Value(std::string_view v);
  JsonWriter& Value(const char* v) { return Value(std::string_view(v)); }
  JsonWriter& Value(const std::string& v) { return Value(std::string_view(v)); }
  template <typename T>
  JsonWriter& Value(const std::optional<T>& v) {
    return v ? Value(*v) : Null();
  }

  // Key(key) followed by Value(v).
  template <typename T>
  JsonWriter& Field(std::string_view key, const T& v) {
    Key(key);
    return Value(v);
  }

  // The document so far; complete once every Begin has its End.
  std::string str() const { return out_.str(); }

  static std::string Escape(std::string_view s);

 private:
  void BeforeValue();
  void NewLine();

  struct Level {
    bool is_object;
    bool empty;
  };
  int indent_;
  std::ostringstream out_;
  std::vector<Level> stack_;
  bool after_key_ = false;
};

}  // namespace slamdb
