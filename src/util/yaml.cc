#include "util/yaml.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>

#include "util/check.h"
#include "util/output_path.h"
#include "util/string_util.h"

namespace slamdb {

namespace {

// Settings files are small; larger inputs are refused rather than parsed.
constexpr size_t kMaxYamlBytes = 16 << 20;
// Paths in messages are shortened beyond this many characters.
constexpr size_t kMaxPathChars = 200;
constexpr size_t kMaxQuotedChars = 80;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

size_t SkipBlanks(std::string_view t, size_t p) {
  while (p < t.size() && IsBlank(t[p])) ++p;
  return p;
}

// True when nothing but blanks and a comment follows position `p`. A '#'
// starts a comment only at the line start or after a blank.
bool RestIsEmpty(std::string_view t, size_t p) {
  const size_t q = SkipBlanks(t, p);
  if (q >= t.size()) return true;
  return t[q] == '#' && (q == 0 || IsBlank(t[q - 1]));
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

void AppendUtf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    *out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    *out += static_cast<char>(0xc0 | (cp >> 6));
    *out += static_cast<char>(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    *out += static_cast<char>(0xe0 | (cp >> 12));
    *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    *out += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    *out += static_cast<char>(0xf0 | (cp >> 18));
    *out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
    *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    *out += static_cast<char>(0x80 | (cp & 0x3f));
  }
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

// Recursive-descent parser over the lines of the document. Block structure is
// decided per line by its indentation (`col`, the column of its first
// content); a "- item" line is re-read as the item alone by moving its `col`
// past the dash, which gives compact nested nodes ("- key: v", "- - x") their
// YAML indentation. Flow collections are read character by character across
// lines. `next_` is the first line not consumed yet.
class YamlParser {
 public:
  YamlParser(std::string_view text, const std::string& source)
      : source_(std::make_shared<const std::string>(source)) {
    if (text.size() > kMaxYamlBytes) {
      throw InputError(source + ": larger than " +
                       std::to_string(kMaxYamlBytes >> 20) +
                       " MiB, not a settings file");
    }
    if (StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
    SplitLines(text);
  }

  YamlNode ParseDocument() {
    const size_t first = NextContent(0);
    if (first == lines_.size()) {
      YamlNode empty;
      empty.source_ = source_;
      return empty;
    }
    YamlNode root = ParseBlock(first, -1, "", 0);
    const size_t rest = NextContent(next_);
    if (rest != lines_.size()) {
      Fail(rest,
           "bad indentation or unexpected content (does not belong to "
           "the structure above)");
    }
    return root;
  }

 private:
  struct Line {
    std::string_view text;
    int number = 0;
    size_t col = 0;           // Column of the first content character.
    bool content = false;     // Not blank and not only a comment.
    bool tab_indent = false;  // A tab before `col`.
  };

  struct KeyScan {
    std::string key;
    size_t value_col = 0;  // Just after the ':'.
  };

  // A position inside a flow collection.
  struct Pos {
    size_t line = 0;
    size_t col = 0;
  };

  [[noreturn]] void Fail(size_t line_index, const std::string& message) const {
    const int number = line_index < lines_.size() ? lines_[line_index].number
                                                  : last_line_number_;
    throw InputError(*source_ + ":" + std::to_string(number) + ": " + message);
  }

  void CheckDepth(size_t line_index, int depth) const {
    if (depth > kMaxYamlDepth) {
      Fail(line_index,
           "nesting deeper than " + std::to_string(kMaxYamlDepth) + " levels");
    }
  }

  // Splits into lines and keeps the document body: leading directives
  // ("%YAML:1.0"), comments and one "---" are dropped, "..." ends it.
  void SplitLines(std::string_view text) {
    std::vector<Line> all;
    size_t start = 0;
    int number = 0;
    while (start <= text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      std::string_view t = text.substr(start, end - start);
      if (!t.empty() && t.back() == '\r') t.remove_suffix(1);
      Line line;
      line.text = t;
      line.number = number < INT_MAX ? ++number : INT_MAX;
      line.col = SkipBlanks(t, 0);
      line.content = line.col < t.size() && t[line.col] != '#';
      line.tab_indent = t.substr(0, line.col).find('\t') != std::string::npos;
      all.push_back(line);
      if (end == text.size()) break;
      start = end + 1;
    }
    last_line_number_ = number;

    size_t begin = 0;
    bool seen_start_marker = false;
    for (; begin < all.size(); ++begin) {
      const std::string_view t = all[begin].text;
      if (!all[begin].content) continue;
      if (!seen_start_marker && t[0] == '%') continue;
      if (!seen_start_marker && IsMarker(t, "---")) {
        if (!RestIsEmpty(t, 3)) {
          throw InputError(*source_ + ":" + std::to_string(all[begin].number) +
                           ": content on the '---' line is not supported");
        }
        seen_start_marker = true;
        continue;
      }
      break;
    }
    size_t end = begin;
    for (; end < all.size(); ++end) {
      const std::string_view t = all[end].text;
      if (IsMarker(t, "---")) {
        throw InputError(*source_ + ":" + std::to_string(all[end].number) +
                         ": several documents in one file are not supported");
      }
      if (IsMarker(t, "...")) {
        for (size_t j = end + 1; j < all.size(); ++j) {
          if (all[j].content) {
            throw InputError(*source_ + ":" + std::to_string(all[j].number) +
                             ": content after the end of the document ('...')");
          }
        }
        break;
      }
    }
    lines_.assign(all.begin() + begin, all.begin() + end);
  }

  // The first content line at or after `i` (lines_.size() if none); block
  // lines may not be indented with tabs.
  size_t NextContent(size_t i) const {
    while (i < lines_.size() && !lines_[i].content) ++i;
    if (i < lines_.size() && lines_[i].tab_indent) {
      Fail(i, "tab character in indentation (use spaces)");
    }
    return i;
  }

  static bool IsSeqItem(const Line& l) {
    return l.col < l.text.size() && l.text[l.col] == '-' &&
           (l.col + 1 == l.text.size() || IsBlank(l.text[l.col + 1]));
  }

  YamlNode MakeNode(YamlNode::Type type, int line_number,
                    const std::string& path) const {
    YamlNode node;
    node.type_ = type;
    node.line_ = line_number;
    node.path_ = path;
    node.source_ = source_;
    return node;
  }

  YamlNode MakeNodeAt(YamlNode::Type type, size_t line_index,
                      const std::string& path) const {
    return MakeNode(type, lines_[line_index].number, path);
  }

  // A quoted scalar starting at `col` (the quote); must end on its line.
  // Returns the value and sets `*end` just after the closing quote.
  std::string ParseQuoted(size_t line_index, size_t col, size_t* end) const {
    const std::string_view t = lines_[line_index].text;
    const char quote = t[col];
    std::string out;
    size_t p = col + 1;
    while (p < t.size()) {
      const char c = t[p];
      if (quote == '\'') {
        if (c == '\'') {
          if (p + 1 < t.size() && t[p + 1] == '\'') {
            out += '\'';
            p += 2;
            continue;
          }
          *end = p + 1;
          return out;
        }
        out += c;
        ++p;
        continue;
      }
      if (c == '"') {
        *end = p + 1;
        return out;
      }
      if (c != '\\') {
        out += c;
        ++p;
        continue;
      }
      if (p + 1 >= t.size()) break;  // Line continuation: not supported.
      const char e = t[p + 1];
      p += 2;
      switch (e) {
        case '0':
          out += '\0';
          break;
        case 'a':
          out += '\a';
          break;
        case 'b':
          out += '\b';
          break;
        case 't':
        case '\t':
          out += '\t';
          break;
        case 'n':
          out += '\n';
          break;
        case 'v':
          out += '\v';
          break;
        case 'f':
          out += '\f';
          break;
        case 'r':
          out += '\r';
          break;
        case 'e':
          out += '\x1b';
          break;
        case ' ':
        case '"':
        case '/':
        case '\\':
          out += e;
          break;
        case 'N':
          AppendUtf8(0x85, &out);
          break;
        case '_':
          AppendUtf8(0xa0, &out);
          break;
        case 'L':
          AppendUtf8(0x2028, &out);
          break;
        case 'P':
          AppendUtf8(0x2029, &out);
          break;
        case 'x':
        case 'u':
        case 'U': {
          const size_t digits = e == 'x' ? 2 : (e == 'u' ? 4 : 8);
          uint32_t cp = 0;
          for (size_t k = 0; k < digits; ++k, ++p) {
            const char h = p < t.size() ? t[p] : '\0';
            int v = -1;
            if (h >= '0' && h <= '9') v = h - '0';
            if (h >= 'a' && h <= 'f') v = h - 'a' + 10;
            if (h >= 'A' && h <= 'F') v = h - 'A' + 10;
            if (v < 0) {
              Fail(line_index, std::string("bad \\") + e +
                                   " escape: expected " +
                                   std::to_string(digits) + " hex digits");
            }
            cp = cp * 16 + static_cast<uint32_t>(v);
          }
          if (cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
            Fail(line_index, "escape is not a valid Unicode code point");
          }
          AppendUtf8(cp, &out);
          break;
        }
        default:
          Fail(line_index, "unknown escape " +
                               QuoteForMessage(std::string("\\") + e) +
                               " in a double-quoted value");
      }
    }
    Fail(line_index, std::string("unterminated ") +
                         (quote == '"' ? "double" : "single") +
                         " quote (quoted values must end on their line)");
  }

  // "key: ..." at the line's `col`: the key and where its value starts, or
  // nullopt when the line is not a mapping entry.
  std::optional<KeyScan> ScanKey(size_t line_index) const {
    const Line& l = lines_[line_index];
    const std::string_view t = l.text;
    const size_t col = l.col;
    const char c0 = t[col];
    if (c0 == '"' || c0 == '\'') {
      size_t end = 0;
      std::string key = ParseQuoted(line_index, col, &end);
      const size_t p = SkipBlanks(t, end);
      if (p < t.size() && t[p] == ':' &&
          (p + 1 == t.size() || IsBlank(t[p + 1]))) {
        return KeyScan{std::move(key), p + 1};
      }
      return std::nullopt;
    }
    if (c0 == '[' || c0 == '{' || c0 == '!' || c0 == '&' || c0 == '*' ||
        c0 == '|' || c0 == '>') {
      return std::nullopt;
    }
    for (size_t p = col; p < t.size(); ++p) {
      if (t[p] == '#' && p > col && IsBlank(t[p - 1])) break;
      if (t[p] == ':' && (p + 1 == t.size() || IsBlank(t[p + 1]))) {
        std::string key = Trim(t.substr(col, p - col));
        if (key.empty()) Fail(line_index, "empty key");
        return KeyScan{std::move(key), p + 1};
      }
    }
    return std::nullopt;
  }

  // The node whose first line is `i`, indented deeper than `parent_indent`.
  YamlNode ParseBlock(size_t i, int parent_indent, const std::string& path,
                      int depth) {
    CheckDepth(i, depth);
    if (IsSeqItem(lines_[i])) return ParseSequence(i, path, depth);
    if (ScanKey(i)) return ParseMap(i, path, depth);
    return ParseValue(i, lines_[i].col, parent_indent, path, depth, false);
  }

  YamlNode ParseMap(size_t i, const std::string& path, int depth) {
    const size_t indent = lines_[i].col;
    YamlNode node = MakeNodeAt(YamlNode::Type::kMap, i, path);
    std::unordered_map<std::string, int> first_line;
    size_t j = i;
    while ((j = NextContent(j)) < lines_.size()) {
      const Line& l = lines_[j];
      if (l.col < indent) break;
      if (l.col > indent) {
        Fail(j, "bad indentation (expected a key at column " +
                    std::to_string(indent + 1) + ")");
      }
      if (IsSeqItem(l)) Fail(j, "expected 'key: value', got a '- ' item");
      std::optional<KeyScan> k = ScanKey(j);
      if (!k) {
        Fail(j, "expected 'key: value', got " +
                    QuoteForMessage(Trim(l.text.substr(l.col))));
      }
      const auto [it, inserted] = first_line.emplace(k->key, l.number);
      if (!inserted) {
        Fail(j, "duplicate key " + QuoteForMessage(k->key) +
                    " (first on line " + std::to_string(it->second) + ")");
      }
      YamlNode value = ParseValue(j, k->value_col, static_cast<int>(indent),
                                  ChildPath(path, k->key), depth + 1, true);
      node.keys_.push_back(std::move(k->key));
      node.children_.push_back(std::move(value));
      j = next_;
    }
    next_ = j;
    return node;
  }

  YamlNode ParseSequence(size_t i, const std::string& path, int depth) {
    const size_t indent = lines_[i].col;
    YamlNode node = MakeNodeAt(YamlNode::Type::kSequence, i, path);
    size_t j = i;
    while ((j = NextContent(j)) < lines_.size()) {
      Line& l = lines_[j];
      if (l.col < indent) break;
      if (l.col > indent) {
        Fail(j, "bad indentation (expected '- ' at column " +
                    std::to_string(indent + 1) + ")");
      }
      if (!IsSeqItem(l)) break;
      CheckDepth(j, depth + 1);
      const std::string item_path = ElementPath(path, node.children_.size());
      YamlNode item;
      if (RestIsEmpty(l.text, l.col + 1)) {
        const size_t k = NextContent(j + 1);
        if (k < lines_.size() && lines_[k].col > indent) {
          item = ParseBlock(k, static_cast<int>(indent), item_path, depth + 1);
        } else {
          item = MakeNodeAt(YamlNode::Type::kScalar, j, item_path);
          next_ = k;
        }
      } else {
        // Re-read the rest of the line as a line of its own.
        l.col = SkipBlanks(l.text, l.col + 1);
        l.tab_indent = false;
        item = ParseBlock(j, static_cast<int>(indent), item_path, depth + 1);
      }
      node.children_.push_back(std::move(item));
      j = next_;
    }
    next_ = j;
    return node;
  }

  // The value starting at column `p` of line `i` (after "key:" when
  // `map_value`, else a node line of its own); an empty rest of the line
  // means a nested block on the following lines, or an empty scalar.
  YamlNode ParseValue(size_t i, size_t p, int parent_indent,
                      const std::string& path, int depth, bool map_value) {
    CheckDepth(i, depth);
    const std::string_view t = lines_[i].text;
    p = SkipBlanks(t, p);
    if (RestIsEmpty(t, p)) {
      const size_t k = NextContent(i + 1);
      if (k < lines_.size()) {
        const Line& next = lines_[k];
        if (static_cast<long long>(next.col) > parent_indent) {
          return ParseBlock(k, parent_indent, path, depth + 1);
        }
        if (map_value && static_cast<long long>(next.col) == parent_indent &&
            IsSeqItem(next)) {
          return ParseSequence(k, path, depth + 1);
        }
      }
      next_ = k;
      return MakeNodeAt(YamlNode::Type::kScalar, i, path);
    }
    const char c = t[p];
    const bool indicator_alone = p + 1 == t.size() || IsBlank(t[p + 1]);
    if (c == '!') {
      size_t e = p;
      while (e < t.size() && !IsBlank(t[e])) ++e;
      YamlNode node =
          ParseValue(i, e, parent_indent, path, depth + 1, map_value);
      if (!node.tag_.empty()) Fail(i, "more than one tag on a value");
      node.tag_ = std::string(t.substr(p, e - p));
      return node;
    }
    if (c == '&' || c == '*') {
      Fail(i, "anchors and aliases ('&', '*') are not supported");
    }
    if (c == '|' || c == '>') {
      Fail(i, "block scalars ('|', '>') are not supported; use a quoted value");
    }
    if ((c == '?' || c == '-') && indicator_alone) {
      Fail(i, c == '?' ? "complex keys ('? ') are not supported"
                       : "a '- ' item cannot start on the line of its key");
    }
    if (c == '[' || c == '{') {
      Pos pos{i, p};
      YamlNode node = ParseFlowNode(&pos, path, depth + 1);
      if (!RestIsEmpty(lines_[pos.line].text, pos.col)) {
        Fail(pos.line, "unexpected text after the closing bracket");
      }
      next_ = pos.line + 1;
      return node;
    }
    YamlNode node = MakeNodeAt(YamlNode::Type::kScalar, i, path);
    if (c == '"' || c == '\'') {
      size_t end = 0;
      node.scalar_ = ParseQuoted(i, p, &end);
      node.quoted_ = true;
      if (!RestIsEmpty(t, end)) {
        Fail(i, "unexpected text after the closing quote");
      }
    } else {
      size_t e = p;
      for (; e < t.size(); ++e) {
        if (t[e] == '#' && e > p && IsBlank(t[e - 1])) break;
        if (t[e] == ':' && (e + 1 == t.size() || IsBlank(t[e + 1]))) {
          Fail(i,
               "unexpected ': ' inside a value (quote the value, or "
               "check the indentation)");
        }
      }
      std::string value(t.substr(p, e - p));
      while (!value.empty() && IsBlank(value.back())) value.pop_back();
      node.scalar_ = std::move(value);
    }
    next_ = i + 1;
    return node;
  }

  // Moves `pos` to the next token of a flow collection opened on line
  // `open_line`, across lines and comments.
  void SkipFlowSpace(Pos* pos, size_t open_line) const {
    while (true) {
      const std::string_view t = lines_[pos->line].text;
      pos->col = SkipBlanks(t, pos->col);
      if (pos->col < t.size() && t[pos->col] == '#' &&
          (pos->col == 0 || IsBlank(t[pos->col - 1]))) {
        pos->col = t.size();
      }
      if (pos->col < t.size()) return;
      if (pos->line + 1 >= lines_.size()) {
        Fail(open_line, "unterminated flow collection (no closing ']' or '}')");
      }
      ++pos->line;
      pos->col = 0;
    }
  }

  static bool IsFlowIndicator(char c) {
    return c == ',' || c == '[' || c == ']' || c == '{' || c == '}';
  }

  // A scalar inside a flow collection: quoted, or plain up to a flow
  // indicator, ": ", " #" or the line end.
  YamlNode ParseFlowScalar(Pos* pos, const std::string& path) {
    const std::string_view t = lines_[pos->line].text;
    YamlNode node = MakeNodeAt(YamlNode::Type::kScalar, pos->line, path);
    const char c = t[pos->col];
    if (c == '"' || c == '\'') {
      size_t end = 0;
      node.scalar_ = ParseQuoted(pos->line, pos->col, &end);
      node.quoted_ = true;
      pos->col = end;
      return node;
    }
    if (c == '&' || c == '*' || c == '|' || c == '>' || c == '#' || c == '?') {
      Fail(pos->line, "unexpected " + QuoteForMessage(std::string(1, c)) +
                          " in a flow collection");
    }
    size_t e = pos->col;
    for (; e < t.size(); ++e) {
      const char d = t[e];
      if (IsFlowIndicator(d)) break;
      if (d == '#' && e > pos->col && IsBlank(t[e - 1])) break;
      if (d == ':' && (e + 1 == t.size() || IsBlank(t[e + 1]) ||
                       IsFlowIndicator(t[e + 1]))) {
        break;
      }
    }
    std::string value(t.substr(pos->col, e - pos->col));
    while (!value.empty() && IsBlank(value.back())) value.pop_back();
    if (value.empty()) {
      Fail(pos->line, "expected a value, got " +
                          QuoteForMessage(std::string(1, t[pos->col])));
    }
    node.scalar_ = std::move(value);
    pos->col = e;
    return node;
  }

  YamlNode ParseFlowNode(Pos* pos, const std::string& path, int depth) {
    CheckDepth(pos->line, depth);
    SkipFlowSpace(pos, pos->line);
    const std::string_view t = lines_[pos->line].text;
    const char c = t[pos->col];
    if (c == '!') {
      size_t e = pos->col;
      while (e < t.size() && !IsBlank(t[e]) && !IsFlowIndicator(t[e])) ++e;
      const std::string tag(t.substr(pos->col, e - pos->col));
      pos->col = e;
      YamlNode node = ParseFlowNode(pos, path, depth + 1);
      if (!node.tag_.empty()) Fail(pos->line, "more than one tag on a value");
      node.tag_ = tag;
      return node;
    }
    if (c != '[' && c != '{') return ParseFlowScalar(pos, path);

    const bool is_map = c == '{';
    const char close = is_map ? '}' : ']';
    const size_t open_line = pos->line;
    YamlNode node =
        MakeNodeAt(is_map ? YamlNode::Type::kMap : YamlNode::Type::kSequence,
                   open_line, path);
    std::unordered_map<std::string, int> first_line;
    ++pos->col;
    while (true) {
      SkipFlowSpace(pos, open_line);
      if (lines_[pos->line].text[pos->col] == close) break;
      if (!is_map) {
        node.children_.push_back(ParseFlowNode(
            pos, ElementPath(path, node.children_.size()), depth + 1));
      } else {
        const size_t key_line = pos->line;
        if (IsFlowIndicator(lines_[pos->line].text[pos->col])) {
          Fail(pos->line, "expected a key in a flow mapping");
        }
        std::string key = ParseFlowScalar(pos, path).scalar_;
        SkipFlowSpace(pos, open_line);
        if (lines_[pos->line].text[pos->col] != ':') {
          Fail(pos->line, "expected ':' after key " + QuoteForMessage(key));
        }
        ++pos->col;
        const auto [it, inserted] =
            first_line.emplace(key, lines_[key_line].number);
        if (!inserted) {
          Fail(key_line, "duplicate key " + QuoteForMessage(key) +
                             " (first on line " + std::to_string(it->second) +
                             ")");
        }
        SkipFlowSpace(pos, open_line);
        const char v = lines_[pos->line].text[pos->col];
        YamlNode value =
            (v == ',' || v == close)
                ? MakeNodeAt(YamlNode::Type::kScalar, pos->line,
                             ChildPath(path, key))
                : ParseFlowNode(pos, ChildPath(path, key), depth + 1);
        node.keys_.push_back(std::move(key));
        node.children_.push_back(std::move(value));
      }
      SkipFlowSpace(pos, open_line);
      const char d = lines_[pos->line].text[pos->col];
      if (d == ',') {
        ++pos->col;
        continue;
      }
      if (d == close) break;
      Fail(pos->line, std::string("expected ',' or '") + close + "', got " +
                          QuoteForMessage(std::string(1, d)));
    }
    ++pos->col;  // The closing bracket.
    return node;
  }

  std::shared_ptr<const std::string> source_;
  std::vector<Line> lines_;
  int last_line_number_ = 0;
  size_t next_ = 0;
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
  return YamlParser(text, source).ParseDocument();
}

YamlNode ReadYamlFile(const std::string& path) {
  return ParseYaml(ReadFileToString(path), path);
}

}  // namespace slamdb
