#include "util/yaml.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

// Settings files are small (a few KiB); larger inputs are refused rather
// than parsed. 1 MiB, not more: yaml-cpp 0.7 scans an unclosed flow
// collection to the end of the input holding every token (measured on this
// machine, Release: 1 MB of '[' takes 1.1 s and 240 MB, 4 MB 4.3 s and
// 940 MB), so the cap bounds the worst case.
constexpr size_t kMaxYamlBytes = 1 << 20;
// Paths in messages are shortened beyond this many characters.
constexpr size_t kMaxPathChars = 200;
constexpr size_t kMaxQuotedChars = 80;
constexpr size_t kMaxMessageChars = 300;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

size_t SkipBlanks(std::string_view t, size_t p) {
  while (p < t.size() && IsBlank(t[p])) ++p;
  return p;
}

// "---" or "..." at column 0 followed by a blank or the line end.
bool IsMarker(std::string_view t, std::string_view marker) {
  return t.substr(0, 3) == marker && (t.size() == 3 || IsBlank(t[3]));
}

std::string Escape(std::string_view s, size_t max_chars) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (out.size() >= max_chars) {
      out += "...";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::string Shorten(std::string s) {
  if (s.size() > kMaxPathChars) {
    s.resize(kMaxPathChars);
    s += "...";
  }
  return s;
}

std::string ChildPath(const std::string& parent, std::string_view key) {
  std::string s = parent;
  if (!s.empty()) s += '.';
  s += key.substr(0, kMaxPathChars + 1);
  return Shorten(std::move(s));
}

std::string ElementPath(const std::string& parent, size_t index) {
  return Shorten(parent + "[" + std::to_string(index) + "]");
}

const char* TypeName(YamlNode::Type type) {
  switch (type) {
    case YamlNode::Type::kScalar:
      return "a scalar";
    case YamlNode::Type::kMap:
      return "a mapping";
    case YamlNode::Type::kSequence:
      return "a sequence";
  }
  return "?";
}

}  // namespace

std::string QuoteForMessage(std::string_view s) {
  return "'" + Escape(s, kMaxQuotedChars) + "'";
}

namespace {

// The text yaml-cpp reads, split into lines, for the few questions its
// events leave open (where an empty value is, whether a quote is closed).
// Lines end at '\n', as yaml-cpp's Mark counts them.
class SourceLines {
 public:
  explicit SourceLines(std::string_view text) : text_(text) {
    starts_.push_back(0);
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') starts_.push_back(i + 1);
    }
  }

  std::string_view text() const { return text_; }

  // The number of the last line (a final '\n' does not start one).
  int LastLine() const {
    size_t n = starts_.size();
    if (n > 1 && starts_.back() == text_.size()) --n;
    return LineNumber(n - 1);
  }

  // The 0-based line holding byte `pos` (clamped to the text).
  size_t LineIndexOf(size_t pos) const {
    pos = std::min(pos, text_.size());
    return static_cast<size_t>(
               std::upper_bound(starts_.begin(), starts_.end(), pos) -
               starts_.begin()) -
           1;
  }

  // The 1-based number of the last line before byte `pos` (the part of its
  // own line before `pos` included) with something other than blanks or a
  // comment; looks back at most kMaxLookBack lines, else `pos`'s own line.
  int ContentLineBefore(size_t pos) const {
    pos = std::min(pos, text_.size());
    const size_t line = LineIndexOf(pos);
    if (HasContent(text_.substr(starts_[line], pos - starts_[line]))) {
      return LineNumber(line);
    }
    for (size_t k = line, n = 0; k > 0 && n < kMaxLookBack; --k, ++n) {
      if (HasContent(Line(k - 1))) return LineNumber(k - 1);
    }
    return LineNumber(line);
  }

  // The content line before `pos` is a "..." document end marker.
  bool DocumentEndBefore(size_t pos) const {
    const size_t line = static_cast<size_t>(ContentLineBefore(pos)) - 1;
    return line < starts_.size() && IsMarker(Line(line), "...");
  }

 private:
  static constexpr size_t kMaxLookBack = 1000;

  static bool HasContent(std::string_view s) {
    size_t p = 0;
    while (p < s.size() && (IsBlank(s[p]) || s[p] == '\r')) ++p;
    return p < s.size() && s[p] != '#';
  }

  static int LineNumber(size_t index) {
    return index < static_cast<size_t>(INT_MAX) ? static_cast<int>(index) + 1
                                                : INT_MAX;
  }

  std::string_view Line(size_t index) const {
    const size_t begin = starts_[index];
    size_t end =
        index + 1 < starts_.size() ? starts_[index + 1] - 1 : text_.size();
    if (end > begin && text_[end - 1] == '\r') --end;
    return text_.substr(begin, end - begin);
  }

  std::string_view text_;
  std::vector<size_t> starts_;
};

}  // namespace

// Builds the YamlNode tree from yaml-cpp's parse events (YAML::Parser and
// YAML::EventHandler, yaml-cpp's public event API) rather than converting
// YAML::Load's tree: that tree shares one node between an anchor and its
// aliases (converting copies each alias, exponentially for nested ones) and
// gives an alias the anchor's Mark; the events give anchors as they come,
// so they are refused before anything is copied, and no second tree is
// built.
//
// yaml-cpp 0.7 accepts a few things YAML does not, or reports them in a way
// the messages cannot use; each check below says which (all measured on
// Debian 12's 0.7.0, see yaml_test.cc):
// - duplicate keys are passed on silently: refused here, naming both lines;
// - "a: 1\nplain\n" reads as {a: 1, plain: null}: a block-mapping key
//   without ':' (its null value has the key's own position) is refused;
// - a quote left open runs silently to the end of the file ("b: \"open\n"
//   gives "open "): refused;
// - "  a: 1\nb: 2\n" reads as two documents (a new one starts at a dedent,
//   without "---"): several documents are refused, with a message that says
//   which of the three cases it is;
// - an empty value ("key:" then a newline) is an OnNull at the next token,
//   often on a later line: its line is the last content line before it.
class YamlBuilder : public YAML::EventHandler {
 public:
  YamlBuilder(const SourceLines& lines,
              std::shared_ptr<const std::string> source)
      : lines_(lines), source_(std::move(source)) {}

  // The document's root; an empty mapping for an empty document.
  YamlNode TakeRoot() {
    if (root_) return std::move(*root_);
    YamlNode empty;
    empty.source_ = source_;
    return empty;
  }

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ == 1) return;
    const size_t pos = Pos(mark);
    if (lines_.text().substr(pos, 3) == "---") {
      Fail(mark, "several documents in one file are not supported");
    }
    if (lines_.DocumentEndBefore(pos)) {
      Fail(mark, "content after the end of the document ('...')");
    }
    Fail(mark,
         "bad indentation or unexpected content (does not belong to the "
         "structure above)");
  }

  void OnDocumentEnd() override {}

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    CheckNoAnchor(mark, anchor);
    const size_t pos = Pos(mark);
    YamlNode node = MakeNode(YamlNode::Type::kScalar, Line(mark), "");
    // "~", "null" written out, or nothing ("key:", "- ", "[1, , 2]"): then
    // `pos` is already the next token, which may be a key named "null".
    const size_t length = NullLiteralLength(pos);
    const bool literal =
        length > 0 && (InKeyPosition() || !ColonFollows(pos + length));
    if (literal) {
      node.scalar_ = std::string(lines_.text().substr(pos, length));
    } else {
      node.line_ = lines_.ContentLineBefore(pos);
    }
    Add(std::move(node), pos, /*is_null=*/true, /*is_empty=*/!literal);
  }

  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    Fail(mark, kNoAnchors);
  }

  void OnAnchor(const YAML::Mark& mark, const std::string&) override {
    Fail(mark, kNoAnchors);
  }

  void OnScalar(const YAML::Mark& mark, const std::string& tag,
                YAML::anchor_t anchor, const std::string& value) override {
    CheckNoAnchor(mark, anchor);
    const size_t pos = Pos(mark);
    YamlNode node = MakeNode(YamlNode::Type::kScalar, Line(mark), tag);
    node.scalar_ = value;
    const size_t quote = SkipTag(pos);
    const std::string_view t = lines_.text();
    node.quoted_ = quote < t.size() && (t[quote] == '"' || t[quote] == '\'');
    if (node.quoted_ && !QuoteCloses(quote)) {
      Fail(LineAt(quote), std::string("unterminated ") +
                              (t[quote] == '"' ? "double" : "single") +
                              " quote (no closing quote before the end of "
                              "the file)");
    }
    Add(std::move(node), pos, /*is_null=*/false, /*is_empty=*/false);
  }

  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag,
                       YAML::anchor_t anchor,
                       YAML::EmitterStyle::value style) override {
    Open(mark, tag, anchor, style, YamlNode::Type::kSequence);
  }

  void OnSequenceEnd() override { Close(); }

  void OnMapStart(const YAML::Mark& mark, const std::string& tag,
                  YAML::anchor_t anchor,
                  YAML::EmitterStyle::value style) override {
    Open(mark, tag, anchor, style, YamlNode::Type::kMap);
  }

  void OnMapEnd() override { Close(); }

 private:
  static constexpr const char* kNoAnchors =
      "anchors and aliases ('&', '*') are not supported";

  // A mapping or sequence whose end event has not come yet.
  struct OpenNode {
    YamlNode node;
    bool block = false;
    // Mappings: a key was read and its value not yet.
    bool has_key = false;
    std::string key;
    int key_line = 0;
    size_t key_pos = 0;
    std::unordered_map<std::string, int> first_line;  // Key -> line.
  };

  [[noreturn]] void Fail(int line, const std::string& message) const {
    throw InputError(*source_ + ":" + std::to_string(line) + ": " + message);
  }
  [[noreturn]] void Fail(const YAML::Mark& mark,
                         const std::string& message) const {
    Fail(Line(mark), message);
  }

  static int Line(const YAML::Mark& mark) {
    return mark.line >= 0 && mark.line < INT_MAX ? mark.line + 1 : 1;
  }
  int LineAt(size_t pos) const {
    return static_cast<int>(
        std::min<size_t>(lines_.LineIndexOf(pos) + 1, INT_MAX));
  }
  size_t Pos(const YAML::Mark& mark) const {
    return mark.pos >= 0
               ? std::min(static_cast<size_t>(mark.pos), lines_.text().size())
               : lines_.text().size();
  }

  void CheckNoAnchor(const YAML::Mark& mark, YAML::anchor_t anchor) const {
    if (anchor != YAML::NullAnchor) Fail(mark, kNoAnchors);
  }

  bool InKeyPosition() const {
    return !open_.empty() && open_.back().node.IsMap() && !open_.back().has_key;
  }

  // "~", "null", "Null" or "NULL" as a whole token at `pos`: its length,
  // else 0.
  size_t NullLiteralLength(size_t pos) const {
    const std::string_view t = lines_.text();
    for (const std::string_view literal : {"~", "null", "Null", "NULL"}) {
      if (t.substr(pos, literal.size()) != literal) continue;
      const size_t end = pos + literal.size();
      if (end == t.size() || std::string_view(" \t\r\n,]}:").find(t[end]) !=
                                 std::string_view::npos) {
        return literal.size();
      }
    }
    return 0;
  }

  bool ColonFollows(size_t pos) const {
    pos = SkipBlanks(lines_.text(), pos);
    return pos < lines_.text().size() && lines_.text()[pos] == ':';
  }

  // Past a tag ("!!str 'x'") and the space after it.
  size_t SkipTag(size_t pos) const {
    const std::string_view t = lines_.text();
    if (pos >= t.size() || t[pos] != '!') return pos;
    while (pos < t.size() && !std::isspace(static_cast<unsigned char>(t[pos])))
      ++pos;
    while (pos < t.size() && std::isspace(static_cast<unsigned char>(t[pos])))
      ++pos;
    return pos;
  }

  // Whether the quoted scalar opening at `pos` has its closing quote
  // (doubled '' in single quotes and \-escapes in double quotes skipped).
  bool QuoteCloses(size_t pos) const {
    const std::string_view t = lines_.text();
    const char quote = t[pos];
    for (size_t i = pos + 1; i < t.size(); ++i) {
      if (quote == '"' && t[i] == '\\') {
        ++i;
      } else if (t[i] == quote) {
        if (quote == '\'' && i + 1 < t.size() && t[i + 1] == '\'') {
          ++i;
        } else {
          return true;
        }
      }
    }
    return false;
  }

  // yaml-cpp gives "!!x" as "tag:yaml.org,2002:x"; written back as "!!x".
  // The non-specific "?" (plain) and "!" (quoted or block) give "".
  static std::string ShortTag(const std::string& tag) {
    static constexpr std::string_view kYamlPrefix = "tag:yaml.org,2002:";
    if (tag == "?" || tag == "!") return "";
    if (StartsWith(tag, kYamlPrefix)) {
      return "!!" + tag.substr(kYamlPrefix.size());
    }
    return tag;
  }

  // The path of the node whose events come next.
  std::string NextPath() const {
    if (open_.empty()) return "";
    const OpenNode& top = open_.back();
    if (top.node.IsSequence()) {
      return ElementPath(top.node.path_, top.node.children_.size());
    }
    return top.has_key ? ChildPath(top.node.path_, top.key) : top.node.path_;
  }

  YamlNode MakeNode(YamlNode::Type type, int line,
                    const std::string& tag) const {
    YamlNode node;
    node.type_ = type;
    node.line_ = line;
    node.tag_ = ShortTag(tag);
    node.path_ = NextPath();
    node.source_ = source_;
    return node;
  }

  void Open(const YAML::Mark& mark, const std::string& tag,
            YAML::anchor_t anchor, YAML::EmitterStyle::value style,
            YamlNode::Type type) {
    CheckNoAnchor(mark, anchor);
    if (open_.size() >= static_cast<size_t>(kMaxYamlDepth)) {
      Fail(mark,
           "nesting deeper than " + std::to_string(kMaxYamlDepth) + " levels");
    }
    OpenNode open;
    open.node = MakeNode(type, Line(mark), tag);
    open.block = style != YAML::EmitterStyle::Flow;
    open_.push_back(std::move(open));
  }

  void Close() {
    THROW_CHECK(!open_.empty());
    OpenNode open = std::move(open_.back());
    open_.pop_back();
    if (open.has_key) {  // Not seen from yaml-cpp 0.7; kept as a null value.
      YamlNode value;
      value.type_ = YamlNode::Type::kScalar;
      value.line_ = open.key_line;
      value.path_ = ChildPath(open.node.path_, open.key);
      value.source_ = source_;
      open.node.keys_.push_back(std::move(open.key));
      open.node.children_.push_back(std::move(value));
    }
    Add(std::move(open.node), 0, /*is_null=*/false, /*is_empty=*/false);
  }

  // A complete node (`pos` where its event was): the root, an element, a
  // key or a key's value.
  void Add(YamlNode node, size_t pos, bool is_null, bool is_empty) {
    if (open_.empty()) {
      if (!is_empty) root_ = std::move(node);
      return;
    }
    OpenNode& top = open_.back();
    if (top.node.IsSequence()) {
      top.node.children_.push_back(std::move(node));
      return;
    }
    if (!top.has_key) {
      // Refused once complete, not at its start: yaml-cpp also reads an
      // unclosed "[[" as a flow pair with a sequence key, and its own
      // syntax error at the end of the input says more.
      if (!node.IsScalar()) {
        Fail(node.line_,
             "complex keys (a mapping or sequence as a key) are not "
             "supported");
      }
      const auto [it, inserted] =
          top.first_line.emplace(node.scalar_, node.line_);
      if (!inserted) {
        Fail(node.line_, "duplicate key " + QuoteForMessage(node.scalar_) +
                             " (first on line " + std::to_string(it->second) +
                             ")");
      }
      top.has_key = true;
      top.key = std::move(node.scalar_);
      top.key_line = node.line_;
      top.key_pos = pos;
      return;
    }
    if (top.block && is_null && pos == top.key_pos) {
      Fail(top.key_line,
           "expected 'key: value', got " + QuoteForMessage(top.key));
    }
    top.node.keys_.push_back(std::move(top.key));
    top.node.children_.push_back(std::move(node));
    top.has_key = false;
  }

  const SourceLines& lines_;
  std::shared_ptr<const std::string> source_;
  std::vector<OpenNode> open_;
  std::optional<YamlNode> root_;
  int documents_ = 0;
};
YamlNode::YamlNode() {
  // One shared, immutable name for nodes not made by the parser.
  static const std::shared_ptr<const std::string> kNoSource =
      std::make_shared<const std::string>("<yaml>");
  source_ = kNoSource;
}

std::string YamlNode::Where() const {
  return *source_ + ":" + std::to_string(line_);
}

void YamlNode::Fail(const std::string& message) const {
  std::string s = Where() + ": ";
  if (!path_.empty()) s += Escape(path_, kMaxPathChars + 3) + ": ";
  throw InputError(s + message);
}

const std::string& YamlNode::AsString() const {
  if (!IsScalar())
    Fail(std::string("expected a value, got ") + TypeName(type_));
  return scalar_;
}

// The scalar conversions are slamdb's own rather than yaml-cpp's as<T>():
// measured on 0.7.0, as<double>() takes ".nan" and ".inf", as<int>()
// refuses "640.0" (written by tools that print every number as a float) and
// as<bool>() refuses 1/0, which the config has always accepted.
double YamlNode::AsDouble() const {
  if (!IsScalar()) {
    Fail(std::string("expected a number, got ") + TypeName(type_));
  }
  const std::optional<double> v = ParseFiniteDouble(scalar_);
  if (!v) Fail("expected a number, got " + QuoteForMessage(scalar_));
  return *v;
}

int YamlNode::AsInt() const {
  if (!IsScalar()) {
    Fail(std::string("expected an integer, got ") + TypeName(type_));
  }
  std::optional<long long> v = ParseInt(scalar_);
  if (!v) {
    const std::optional<double> d = ParseFiniteDouble(scalar_);
    if (d && std::floor(*d) == *d && std::abs(*d) < 1e18) {
      v = static_cast<long long>(*d);
    }
  }
  if (!v) Fail("expected an integer, got " + QuoteForMessage(scalar_));
  if (*v < INT_MIN || *v > INT_MAX) {
    Fail("integer out of range: " + QuoteForMessage(scalar_));
  }
  return static_cast<int>(*v);
}

bool YamlNode::AsBool() const {
  if (!IsScalar())
    Fail(std::string("expected true or false, got ") + TypeName(type_));
  const std::string s = ToLower(Trim(scalar_));
  if (s == "true" || s == "yes" || s == "on" || s == "1") return true;
  if (s == "false" || s == "no" || s == "off" || s == "0") return false;
  Fail("expected true or false, got " + QuoteForMessage(scalar_));
}

std::vector<double> YamlNode::AsDoubleVector() const {
  if (!IsSequence()) {
    Fail(std::string("expected a sequence of numbers, got ") +
         (IsScalar() ? QuoteForMessage(scalar_) : TypeName(type_)));
  }
  std::vector<double> out;
  out.reserve(children_.size());
  for (const YamlNode& child : children_) out.push_back(child.AsDouble());
  return out;
}

YamlMatrix YamlNode::AsMatrix() const {
  if (!IsMap()) {
    Fail(std::string("expected a matrix (rows, cols, data), got ") +
         TypeName(type_));
  }
  YamlMatrix m;
  m.rows = GetInt("rows");
  m.cols = GetInt("cols");
  m.data = GetDoubleVector("data");
  if (m.rows <= 0 || m.cols <= 0) {
    Fail("matrix rows and cols must be positive (got " +
         std::to_string(m.rows) + "x" + std::to_string(m.cols) + ")");
  }
  const long long expected = static_cast<long long>(m.rows) * m.cols;
  if (static_cast<long long>(m.data.size()) != expected) {
    Fail("matrix data has " + std::to_string(m.data.size()) +
         " numbers, rows x cols = " + std::to_string(m.rows) + "x" +
         std::to_string(m.cols) + " needs " + std::to_string(expected));
  }
  return m;
}

const YamlNode* YamlNode::Find(std::string_view key) const {
  if (!IsMap()) return nullptr;
  for (size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == key) return &children_[i];
  }
  return nullptr;
}

const YamlNode& YamlNode::Get(std::string_view key) const {
  if (const YamlNode* node = Find(key)) return *node;
  if (!IsMap()) {
    Fail("expected a mapping with key " + QuoteForMessage(key) + ", got " +
         (IsScalar() ? QuoteForMessage(scalar_) : TypeName(type_)));
  }
  if (path_.empty()) {
    throw InputError(*source_ + ": missing key " + QuoteForMessage(key));
  }
  Fail("missing key " + QuoteForMessage(key));
}

std::optional<double> YamlNode::GetOptionalDouble(std::string_view key) const {
  const YamlNode* node = Find(key);
  if (node == nullptr) return std::nullopt;
  return node->AsDouble();
}

std::optional<std::string> YamlNode::GetOptionalString(
    std::string_view key) const {
  const YamlNode* node = Find(key);
  if (node == nullptr) return std::nullopt;
  return node->AsString();
}

const YamlNode& YamlNode::operator[](size_t i) const {
  THROW_CHECK_LT(i, children_.size());
  return children_[i];
}

YamlNode ParseYaml(std::string_view text, const std::string& source) {
  if (text.size() > kMaxYamlBytes) {
    throw InputError(source + ": larger than " +
                     std::to_string(kMaxYamlBytes >> 20) +
                     " MiB, not a settings file");
  }
  // yaml-cpp skips a UTF-8 byte order mark too; removed here so that its
  // Mark positions index `text`.
  if (StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
  const SourceLines lines(text);
  YamlBuilder builder(lines, std::make_shared<const std::string>(source));
  std::istringstream in{std::string(text)};
  try {
    YAML::Parser parser(in);
    while (parser.HandleNextDocument(builder)) {
    }
  } catch (const YAML::Exception& e) {
    // yaml-cpp's own message, on one line, after FILE:LINE.
    // At the end of the input its Mark is past the last line; that line is
    // named instead.
    std::string where = source;
    if (!e.mark.is_null()) {
      where +=
          ":" + std::to_string(std::min(e.mark.line + 1, lines.LastLine()));
    }
    throw InputError(where + ": " + Escape(e.msg, kMaxMessageChars));
  }
  return builder.TakeRoot();
}

YamlNode ReadYamlFile(const std::string& path) {
  return ParseYaml(ReadFileToString(path), path);
}

}  // namespace slamdb
