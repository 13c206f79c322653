// The YAML reader of camera files, ORB-SLAM3 settings and slamdb's own
// config: yaml-cpp parses, and its tree comes out as an immutable YamlNode
// (scalars keep their text, mappings their keys in file order). On top of
// what yaml-cpp checks, the reader refuses:
// - duplicate keys ("FILE:LINE: duplicate key 'a' (first on line 1)");
// - anchors and aliases, more than one document, mappings or sequences as
//   keys, nesting deeper than kMaxYamlDepth;
// - a block-mapping line without ':' and a quote left open to the end of the
//   file, both of which yaml-cpp 0.7 accepts.
// OpenCV's "%YAML:1.0" first line is read as yaml-cpp reads it (an unknown
// directive, ignored); tags ("!!opencv-matrix") are recorded on the node,
// and an OpenCV matrix is an ordinary mapping with rows, cols, dt and data
// (see AsMatrix()).
//
// Keys are plain strings: "Camera.fx" is one key, not a path. The typed
// accessors convert the text and report failures as InputError
// "FILE:LINE: PATH: expected a number, got 'abc'". Parse errors are
// InputError "FILE:LINE: what is wrong" on one line (yaml-cpp's own message
// for syntax errors). Arbitrary input never crashes or hangs the reader.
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

// Deeper nesting of mappings and sequences is a parse error.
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

  // 1-based line where the node starts: its tag if it has one, else its
  // first key, element or character; for an empty value ("key:") the line
  // it is missing from.
  int line() const { return line_; }
  // The file (or source name) it was parsed from.
  const std::string& source() const { return *source_; }
  // Keys and indices from the root: "Camera.fx", "T_BS.data[3]"; "" for the
  // root. Very long paths are shortened (messages only).
  const std::string& path() const { return path_; }
  // "FILE:LINE", the prefix of every message about this node.
  std::string Where() const;
  // The tag written before the node ("!!opencv-matrix", "!local"), or "";
  // lost on an empty value ("key: !!str" with nothing after it).
  const std::string& tag() const { return tag_; }
  // True for a quoted scalar ('single' or "double"; not | or > blocks).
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
  friend class YamlBuilder;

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
