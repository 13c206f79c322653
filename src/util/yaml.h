// A small reader for the YAML subset used by camera files, ORB-SLAM3 settings
// and slamdb's own config:
// - "%YAML:1.0" / "%YAML 1.2" directive lines and a "---" start marker are
//   skipped; "..." ends the document; '#' starts a comment (outside quotes);
// - block mappings and block sequences ("- x", "- key: v") nested by
//   indentation (spaces only; a tab in indentation is an error);
// - plain, "double" (with \ escapes) and 'single' quoted scalars on one line;
// - flow sequences "[1, 2, 3]" and flow mappings "{a: 1}", which may span
//   lines;
// - tags ("!!opencv-matrix") are recorded on the node; an OpenCV matrix is
//   an ordinary mapping with rows, cols, dt and data (see AsMatrix()).
// Not supported (clear errors): anchors/aliases, block scalars (| >),
// multi-line plain or quoted scalars, complex keys, several documents.
//
// Keys are plain strings: "Camera.fx" is one key, not a path. Scalars keep
// their text; the typed accessors convert it and report failures as
// InputError "FILE:LINE: PATH: expected a number, got 'abc'". Parse errors
// are InputError "FILE:LINE: what is wrong". Arbitrary input never crashes
// or hangs the parser: nesting depth is bounded (kMaxYamlDepth) and the work
// is linear in the input size.
//
// Thread safety: YamlNode is an immutable value after parsing; concurrent
// reads are safe.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slamdb {

// Deeper nesting (block or flow) is a parse error.
inline constexpr int kMaxYamlDepth = 64;

// A dense row-major matrix read from a mapping with rows, cols and data (an
// OpenCV "!!opencv-matrix" or EuRoC's "T_BS").
struct YamlMatrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;
};

class YamlNode {
 public:
  enum class Type { kScalar, kMap, kSequence };

  // An empty mapping (what an empty document parses to).
  YamlNode();

  Type type() const { return type_; }
  bool IsScalar() const { return type_ == Type::kScalar; }
  bool IsMap() const { return type_ == Type::kMap; }
  bool IsSequence() const { return type_ == Type::kSequence; }

  // 1-based line where the node starts.
  int line() const { return line_; }
  // The file (or source name) it was parsed from.
  const std::string& source() const { return *source_; }
  // Keys and indices from the root: "Camera.fx", "T_BS.data[3]"; "" for the
  // root. Very long paths are shortened (messages only).
  const std::string& path() const { return path_; }
  // "FILE:LINE", the prefix of every message about this node.
  std::string Where() const;
  // The tag written before the node ("!!opencv-matrix"), or "".
  const std::string& tag() const { return tag_; }
  // True for a quoted scalar.
  bool quoted() const { return quoted_; }

  // Scalar conversions; each throws InputError naming FILE:LINE and the path
  // when the node is not a scalar or its text does not convert.
  // The text of a scalar (an empty value "key:" gives "").
  const std::string& AsString() const;
  // A finite number ("nan", "inf", "abc", "" are errors).
  double AsDouble() const;
  // An integer in int range; "640.0" is accepted, "640.5" is not.
  int AsInt() const;
  // true/false, yes/no, on/off, 1/0 (any case).
  bool AsBool() const;
  // A sequence of numbers.
  std::vector<double> AsDoubleVector() const;
  // A mapping with integer rows, cols > 0 and rows * cols numbers in data.
  YamlMatrix AsMatrix() const;

  // Mappings. Keys keep their file order. On a non-mapping, Find() returns
  // nullptr and Has() false; the Get*() functions throw.
  bool Has(std::string_view key) const { return Find(key) != nullptr; }
  const YamlNode* Find(std::string_view key) const;
  // Throws InputError "FILE: missing key 'Camera.fx'" (with the line and the
  // path of a nested mapping).
  const YamlNode& Get(std::string_view key) const;
  const std::vector<std::string>& keys() const { return keys_; }
  double GetDouble(std::string_view key) const { return Get(key).AsDouble(); }
  int GetInt(std::string_view key) const { return Get(key).AsInt(); }
  bool GetBool(std::string_view key) const { return Get(key).AsBool(); }
  const std::string& GetString(std::string_view key) const {
    return Get(key).AsString();
  }
  std::vector<double> GetDoubleVector(std::string_view key) const {
    return Get(key).AsDoubleVector();
  }
  // Nullopt when the key is absent; a present but bad value still throws.
  std::optional<double> GetOptionalDouble(std::string_view key) const;
  std::optional<std::string> GetOptionalString(std::string_view key) const;

  // Sequences and mappings: the number of elements (entries); 0 for scalars.
  size_t size() const { return children_.size(); }
  // The i-th element (value of the i-th entry of a mapping). Throws
  // CheckError when out of range.
  const YamlNode& operator[](size_t i) const;
  const std::vector<YamlNode>& children() const { return children_; }

  // Throws InputError "FILE:LINE: PATH: MESSAGE".
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  friend class YamlParser;

  Type type_ = Type::kMap;
  int line_ = 1;
  bool quoted_ = false;
  std::string scalar_;
  std::string tag_;
  std::string path_;
  std::vector<std::string> keys_;  // Mappings: parallel to children_.
  std::vector<YamlNode> children_;
  std::shared_ptr<const std::string> source_;
};

// Parses `text`; `source` names it in messages (usually the file path).
// Throws InputError on malformed input.
YamlNode ParseYaml(std::string_view text, const std::string& source);

// Reads and parses a file; throws InputError naming the file when it cannot
// be read or parsed.
YamlNode ReadYamlFile(const std::string& path);

// `s` in single quotes for a one-line message: non-printable bytes escaped
// as \xHH, long strings shortened.
std::string QuoteForMessage(std::string_view s);

}  // namespace slamdb
