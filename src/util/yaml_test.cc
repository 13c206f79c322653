#include "util/yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "util/check.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The InputError message of parsing `text` as "f.yaml" ("" if it parses).
std::string ParseError(const std::string& text) {
  try {
    ParseYaml(text, "f.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The InputError message of `f(node)` on the parsed `text`.
template <typename F>
std::string AccessError(const std::string& text, F f) {
  const YamlNode root = ParseYaml(text, "f.yaml");
  try {
    f(root);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Yaml, OpenCvStyleSettings) {
  const std::string text =
      "%YAML:1.0\n"
      "---\n"
      "#-----------\n"
      "# Camera Parameters.\n"
      "Camera.type: \"PinHole\"\n"
      "Camera.fx: 517.306408   # focal length\n"
      "Camera.k2: -9.53104e-01\n"
      "Camera.width: 640\n"
      "name: 'it''s # not a comment'\n"
      "empty:\n"
      "T_b_c1: !!opencv-matrix\n"
      "   rows: 2\n"
      "   cols: 3\n"
      "   dt: f\n"
      "   data: [1.0, 2.0, 3.0,\n"
      "          # a comment inside the flow sequence\n"
      "          4.0, 5.0, 6]\n"
      "url: http://x.org/a#b\n";
  const YamlNode root = ParseYaml(text, "f.yaml");
  ASSERT_TRUE(root.IsMap());
  EXPECT_EQ(root.keys().size(), 8u);
  EXPECT_EQ(root.keys()[0], "Camera.type");
  EXPECT_EQ(root.GetString("Camera.type"), "PinHole");
  EXPECT_TRUE(root.Get("Camera.type").quoted());
  EXPECT_DOUBLE_EQ(root.GetDouble("Camera.fx"), 517.306408);
  EXPECT_DOUBLE_EQ(root.GetDouble("Camera.k2"), -0.953104);
  EXPECT_EQ(root.GetInt("Camera.width"), 640);
  EXPECT_EQ(root.Get("Camera.width").line(), 8);
  EXPECT_EQ(root.GetString("name"), "it's # not a comment");
  EXPECT_EQ(root.GetString("empty"), "");
  EXPECT_EQ(root.GetString("url"), "http://x.org/a#b");
  const YamlNode& m = root.Get("T_b_c1");
  EXPECT_EQ(m.tag(), "!!opencv-matrix");
  // A tagged node starts at its tag (yaml-cpp's Mark), on the key's line.
  EXPECT_EQ(m.line(), 11);
  EXPECT_EQ(m.GetString("dt"), "f");
  const YamlMatrix matrix = m.AsMatrix();
  EXPECT_EQ(matrix.rows, 2);
  EXPECT_EQ(matrix.cols, 3);
  EXPECT_EQ(matrix.data, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(m.Get("data")[5].line(), 17);
  EXPECT_EQ(m.Get("data")[5].path(), "T_b_c1.data[5]");
  EXPECT_FALSE(root.Has("Camera"));
  EXPECT_EQ(root.Find("nope"), nullptr);
}

TEST(Yaml, NestedBlocksAndSequences) {
  const std::string text =
      "%YAML 1.2\n"
      "outer:\n"
      "  inner:\n"
      "    value: 3\n"
      "  list:\n"
      "    - 1\n"
      "    -   2   # two\n"
      "    -\n"
      "      deep: x\n"
      "  same_indent:\n"
      "  - a\n"
      "  - b\n"
      "  items:\n"
      "    - name: first\n"
      "      size: 1\n"
      "    - name: second\n"
      "    - - 7\n"
      "      - 8\n"
      "    - [9, 10]\n"
      "    -\n"
      "top: {a: 1, 'b c': [x, \"y\"], d: {e: f}, g: }\n"
      "...\n"
      "# only comments after the end\n";
  const YamlNode root = ParseYaml(text, "f.yaml");
  const YamlNode& outer = root.Get("outer");
  EXPECT_EQ(outer.Get("inner").GetInt("value"), 3);
  EXPECT_EQ(outer.Get("inner").Get("value").path(), "outer.inner.value");
  const YamlNode& list = outer.Get("list");
  ASSERT_TRUE(list.IsSequence());
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[1].AsString(), "2");
  EXPECT_EQ(list[2].GetString("deep"), "x");
  EXPECT_EQ(list[2].Get("deep").path(), "outer.list[2].deep");
  const YamlNode& same = outer.Get("same_indent");
  ASSERT_EQ(same.size(), 2u);
  EXPECT_EQ(same[1].AsString(), "b");
  const YamlNode& items = outer.Get("items");
  ASSERT_EQ(items.size(), 5u);
  EXPECT_EQ(items[0].GetString("name"), "first");
  EXPECT_EQ(items[0].GetInt("size"), 1);
  EXPECT_EQ(items[1].keys(), std::vector<std::string>{"name"});
  ASSERT_TRUE(items[2].IsSequence());
  EXPECT_EQ(items[2].AsDoubleVector(), (std::vector<double>{7, 8}));
  EXPECT_EQ(items[3].AsDoubleVector(), (std::vector<double>{9, 10}));
  EXPECT_EQ(items[4].AsString(), "");
  const YamlNode& top = root.Get("top");
  EXPECT_EQ(top.GetInt("a"), 1);
  EXPECT_EQ(top.Get("b c")[1].AsString(), "y");
  EXPECT_EQ(top.Get("d").GetString("e"), "f");
  EXPECT_EQ(top.GetString("g"), "");
}

TEST(Yaml, QuotedScalars) {
  const YamlNode root = ParseYaml(
      "a: \"tab\\there \\\"q\\\" \\u00e9 \\x41\"\n"
      "'quoted key': 'x'\n"
      "b: \"# not a comment\"  # comment\n",
      "f.yaml");
  EXPECT_EQ(root.GetString("a"), "tab\there \"q\" \xc3\xa9 A");
  EXPECT_EQ(root.GetString("quoted key"), "x");
  EXPECT_EQ(root.GetString("b"), "# not a comment");
}

TEST(Yaml, EmptyDocumentIsAnEmptyMap) {
  for (const char* text : {"", "# nothing\n\n", "%YAML:1.0\n---\n"}) {
    const YamlNode root = ParseYaml(text, "f.yaml");
    EXPECT_TRUE(root.IsMap());
    EXPECT_EQ(root.size(), 0u);
  }
}

// OpenCV's "%YAML:1.0" needs no rewriting: yaml-cpp 0.7 ignores it as an
// unknown directive, "---" or not, and the lines stay the file's.
TEST(Yaml, OpenCvDirectiveAndByteOrderMark) {
  const YamlNode root = ParseYaml("%YAML:1.0\n\na: 1\nb:\n", "f.yaml");
  EXPECT_EQ(root.GetInt("a"), 1);
  EXPECT_EQ(root.Get("a").line(), 3);
  EXPECT_EQ(root.Get("b").line(), 4);
  // A UTF-8 byte order mark is dropped before yaml-cpp, so that the byte
  // positions in its Marks index the text yaml.cc looks at.
  const YamlNode bom = ParseYaml(
      "\xEF\xBB\xBF"
      "a: 'x'\nb:\nc: 1\n",
      "f.yaml");
  EXPECT_TRUE(bom.Get("a").quoted());
  EXPECT_EQ(bom.GetString("b"), "");
  EXPECT_EQ(bom.Get("b").line(), 2);
  EXPECT_EQ(ParseError("\xEF\xBB\xBF"
                       "a: 1\nb: \"open\n"),
            "f.yaml:2: unterminated double quote (no closing quote before "
            "the end of the file)");
}

TEST(Yaml, CrLfLineEnds) {
  const YamlNode root = ParseYaml("a: 1\r\nb:\r\n  - x\r\n", "f.yaml");
  EXPECT_EQ(root.GetInt("a"), 1);
  EXPECT_EQ(root.Get("b")[0].AsString(), "x");
}

TEST(Yaml, TypedAccessorErrorsNameFileLineAndKey) {
  const std::string text =
      "Camera.fx: abc\n"
      "Camera.fy: nan\n"
      "Camera.cx: .inf\n"
      "Camera.cy:\n"
      "width: 640.5\n"
      "flag: maybe\n"
      "nested:\n"
      "  data: [1, x]\n"
      "big: 99999999999\n";
  auto get_double = [](const char* key) {
    return [key](const YamlNode& n) { n.GetDouble(key); };
  };
  EXPECT_EQ(AccessError(text, get_double("Camera.fx")),
            "f.yaml:1: Camera.fx: expected a number, got 'abc'");
  EXPECT_EQ(AccessError(text, get_double("Camera.fy")),
            "f.yaml:2: Camera.fy: expected a number, got 'nan'");
  EXPECT_EQ(AccessError(text, get_double("Camera.cx")),
            "f.yaml:3: Camera.cx: expected a number, got '.inf'");
  EXPECT_EQ(AccessError(text, get_double("Camera.cy")),
            "f.yaml:4: Camera.cy: expected a number, got ''");
  EXPECT_EQ(AccessError(text, get_double("Camera.k1")),
            "f.yaml: missing key 'Camera.k1'");
  EXPECT_EQ(AccessError(text, get_double("nested")),
            "f.yaml:8: nested: expected a number, got a mapping");
  EXPECT_EQ(AccessError(text, [](const YamlNode& n) { n.GetInt("width"); }),
            "f.yaml:5: width: expected an integer, got '640.5'");
  EXPECT_EQ(AccessError(text, [](const YamlNode& n) { n.GetInt("big"); }),
            "f.yaml:9: big: integer out of range: '99999999999'");
  EXPECT_EQ(AccessError(text, [](const YamlNode& n) { n.GetBool("flag"); }),
            "f.yaml:6: flag: expected true or false, got 'maybe'");
  EXPECT_EQ(AccessError(text,
                        [](const YamlNode& n) {
                          n.Get("nested").GetDoubleVector("data");
                        }),
            "f.yaml:8: nested.data[1]: expected a number, got 'x'");
  EXPECT_EQ(
      AccessError(text, [](const YamlNode& n) { n.Get("nested").Get("rows"); }),
      "f.yaml:8: nested: missing key 'rows'");
  EXPECT_EQ(
      AccessError(text, [](const YamlNode& n) { n.Get("nested").AsMatrix(); }),
      "f.yaml:8: nested: missing key 'rows'");
  EXPECT_EQ(AccessError("m:\n  rows: 2\n  cols: 2\n  data: [1, 2, 3]\n",
                        [](const YamlNode& n) { n.Get("m").AsMatrix(); }),
            "f.yaml:2: m: matrix data has 3 numbers, rows x cols = 2x2 "
            "needs 4");
  EXPECT_EQ(AccessError("a: \"x\\u0001y\"\n",
                        [](const YamlNode& n) { n.GetDouble("a"); }),
            "f.yaml:1: a: expected a number, got 'x\\x01y'");
}

// Syntax errors are yaml-cpp's messages (0.7.0, Debian 12) after FILE:LINE.
TEST(Yaml, SyntaxErrorsAreYamlCppMessagesAfterFileAndLine) {
  EXPECT_EQ(ParseError("a: 1\n\tb: 2\n"),
            "f.yaml:2: illegal tab when looking for indentation");
  EXPECT_EQ(ParseError("a:\n  b: 1\n   c: 2\n"), "f.yaml:3: illegal map value");
  EXPECT_EQ(ParseError("a: 1\n  b: 2\n"), "f.yaml:2: illegal map value");
  EXPECT_EQ(ParseError("a:\n    b: 1\n  c: 2\n"),
            "f.yaml:3: end of map not found");
  EXPECT_EQ(ParseError("d: [1] x\n"), "f.yaml:1: end of map not found");
  EXPECT_EQ(ParseError("a: \"x\" y\n"), "f.yaml:1: end of map not found");
  EXPECT_EQ(ParseError("a: b: c\n"), "f.yaml:1: illegal map value");
  EXPECT_EQ(ParseError("just text\nmore: 1\n"), "f.yaml:2: illegal map value");
  EXPECT_EQ(ParseError("a: 1\n- b\n"), "f.yaml:2: end of map not found");
  EXPECT_EQ(ParseError("a: - b\n"), "f.yaml:1: illegal block entry");
  EXPECT_EQ(ParseError("a: \"\\q\"\n"),
            "f.yaml:1: unknown escape character: q");
  EXPECT_EQ(ParseError("a: \"\\uD800\"\n"), "f.yaml:1: invalid unicode: 55296");
  EXPECT_EQ(ParseError("%YAML 2.0\na: 1\n"),
            "f.yaml:1: YAML major version too large");
  // At the end of the input yaml-cpp's Mark is one past the last line.
  EXPECT_EQ(ParseError("a: 1\nd: [1, 2,\n  3\n"),
            "f.yaml:3: end of sequence flow not found");
  // yaml-cpp reads an unclosed "[[" as a flow pair with a sequence key.
  EXPECT_EQ(ParseError("a: [[1, 2\n"),
            "f.yaml:1: end of sequence flow not found");
  // Control characters in yaml-cpp's message are escaped: one line.
  EXPECT_EQ(ParseError("a: \"\\\x01\"\n"),
            "f.yaml:1: unknown escape character: \\x01");
}

// What yaml-cpp 0.7 lets through and yaml.cc refuses, with its own messages.
TEST(Yaml, RefusedOnTopOfYamlCpp) {
  EXPECT_EQ(ParseError("a: 1\nb: 2\na: 3\n"),
            "f.yaml:3: duplicate key 'a' (first on line 1)");
  EXPECT_EQ(ParseError("m: {x: 1,\n  x: 2}\n"),
            "f.yaml:2: duplicate key 'x' (first on line 1)");
  EXPECT_EQ(ParseError("a:\n  b: 1\nc:\n  b: 2\n"), "");  // Other mappings.
  EXPECT_EQ(ParseError("a: 1\nplain\n"),
            "f.yaml:2: expected 'key: value', got 'plain'");
  EXPECT_EQ(ParseError("a: 1\nb: \"open\n"),
            "f.yaml:2: unterminated double quote (no closing quote before "
            "the end of the file)");
  EXPECT_EQ(ParseError("a: 'it''s\nb: 1\n"),
            "f.yaml:1: unterminated single quote (no closing quote before "
            "the end of the file)");
  EXPECT_EQ(ParseError("a: !!str \"open\\\"\n"),
            "f.yaml:1: unterminated double quote (no closing quote before "
            "the end of the file)");
  EXPECT_EQ(ParseError("  a: 1\nb: 2\n"),
            "f.yaml:2: bad indentation or unexpected content (does not "
            "belong to the structure above)");
  EXPECT_EQ(ParseError("a: 1\n---\nb: 2\n"),
            "f.yaml:2: several documents in one file are not supported");
  EXPECT_EQ(ParseError("a: 1\n...\n# c\n\nb: 2\n"),
            "f.yaml:5: content after the end of the document ('...')");
  EXPECT_EQ(ParseError("a: &anchor 1\n"),
            "f.yaml:1: anchors and aliases ('&', '*') are not supported");
  // An alias fails at its anchor; one without is yaml-cpp's error.
  EXPECT_EQ(ParseError("a: &x 1\nb: *x\n"),
            "f.yaml:1: anchors and aliases ('&', '*') are not supported");
  EXPECT_EQ(ParseError("a: 1\nb: *anchor\n"),
            "f.yaml:2: the referenced anchor is not defined");
  EXPECT_EQ(ParseError("a: 1\n[x, y]: 2\n"),
            "f.yaml:2: complex keys (a mapping or sequence as a key) are not "
            "supported");
  EXPECT_EQ(ParseError("[[a]: 1]\n"),
            "f.yaml:1: complex keys (a mapping or sequence as a key) are not "
            "supported");
  EXPECT_EQ(ParseError("? {x: 1}\n: 2\n"),
            "f.yaml:1: complex keys (a mapping or sequence as a key) are not "
            "supported");
}

// Valid YAML the old hand-written subset refused, and what yaml-cpp makes of
// two things YAML does not allow.
TEST(Yaml, YamlCppReadsMoreThanTheOldSubset) {
  const YamlNode root = ParseYaml(
      "block: |\n  two\n  lines\n"
      "folded: >\n  one\n  line\n"
      "multi: \"a\n  b\"\n"
      "pair: [1 2 : 3]\n"
      "holes: [1, , 3]\n"
      "tagged: !!str 'x'\n",
      "f.yaml");
  EXPECT_EQ(root.GetString("block"), "two\nlines\n");
  EXPECT_FALSE(root.Get("block").quoted());
  EXPECT_EQ(root.GetString("folded"), "one line\n");
  EXPECT_EQ(root.GetString("multi"), "a b");
  EXPECT_EQ(root.Get("multi").line(), 7);
  EXPECT_EQ(root.Get("pair")[0].GetString("1 2"), "3");
  // yaml-cpp reads an empty flow entry as an empty value, which no number
  // accessor takes.
  EXPECT_EQ(AccessError("holes: [1, , 3]\n",
                        [](const YamlNode& n) { n.GetDoubleVector("holes"); }),
            "f.yaml:1: holes[1]: expected a number, got ''");
  EXPECT_EQ(root.Get("tagged").tag(), "!!str");
  EXPECT_TRUE(root.Get("tagged").quoted());
  EXPECT_EQ(root.GetString("tagged"), "x");
}

// Empty values are on the line of their key or dash; "~" and "null" keep
// their text, also as keys.
TEST(Yaml, EmptyAndNullValues) {
  const YamlNode root = ParseYaml(
      "e:\n"
      "null: 1\n"
      "n: null\n"
      "t:   ~   # comment\n"
      "s:\n"
      "  -\n"
      "  # comment\n"
      "\n"
      "  -\n"
      "  - ~\n"
      "f: {g: , h: 2}\n"
      "last:\n",
      "f.yaml");
  ASSERT_EQ(root.keys(), (std::vector<std::string>{"e", "null", "n", "t", "s",
                                                   "f", "last"}));
  EXPECT_EQ(root.GetString("e"), "");
  EXPECT_EQ(root.Get("e").line(), 1);
  EXPECT_EQ(root.GetInt("null"), 1);
  EXPECT_EQ(root.GetString("n"), "null");
  EXPECT_EQ(root.Get("n").line(), 3);
  EXPECT_EQ(root.GetString("t"), "~");
  const YamlNode& s = root.Get("s");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].AsString(), "");
  EXPECT_EQ(s[0].line(), 6);
  EXPECT_EQ(s[1].line(), 9);
  EXPECT_EQ(s[2].AsString(), "~");
  EXPECT_EQ(s[2].line(), 10);
  EXPECT_EQ(root.Get("f").GetString("g"), "");
  EXPECT_EQ(root.Get("f").Get("g").line(), 11);
  EXPECT_EQ(root.GetString("last"), "");
  EXPECT_EQ(root.Get("last").line(), 12);
  EXPECT_EQ(root.Get("last").path(), "last");
}

TEST(Yaml, DeepNestingIsAnErrorNotACrash) {
  const int n = 10000;
  EXPECT_THAT(ParseError(std::string(n, '[') + std::string(n, ']')),
              HasSubstr("nesting deeper than 64 levels"));
  std::string dashes;
  for (int i = 0; i < n; ++i) dashes += "- ";
  EXPECT_THAT(ParseError(dashes + "x\n"), HasSubstr("nesting deeper"));
  std::string maps;
  for (int i = 0; i < 200; ++i) maps += std::string(i, ' ') + "k:\n";
  EXPECT_THAT(ParseError(maps), HasSubstr("nesting deeper"));
  std::string tags;
  for (int i = 0; i < n; ++i) tags += "!t ";
  // yaml-cpp refuses the second tag.
  EXPECT_EQ(ParseError("a: " + tags + "1\n"),
            "f.yaml:1: cannot assign multiple tags to the same node");
  // Just within the limit parses.
  const int ok = kMaxYamlDepth / 2;
  EXPECT_EQ(ParseError(std::string(ok, '[') + std::string(ok, ']')), "");
}

// 100000 keys fit under the 1 MiB cap and parse; a larger input is refused
// before yaml-cpp sees it (an unclosed flow collection costs it about 1 s
// and 240 MB per MB).
TEST(Yaml, ManyKeysParseAndTheSizeIsCapped) {
  std::string text;
  const int n = 100000;
  for (int i = 0; i < n; ++i)
    text += "k" + std::to_string(i) + ": " + std::to_string(i % 10) + "\n";
  ASSERT_LE(text.size(), size_t{1} << 20);
  const YamlNode root = ParseYaml(text, "f.yaml");
  ASSERT_EQ(root.size(), static_cast<size_t>(n));
  EXPECT_EQ(root.GetInt("k99999"), 9);
  EXPECT_EQ(root.Get("k99999").line(), n);
  EXPECT_EQ(ParseError(std::string((1 << 20) + 1, '[')),
            "f.yaml: larger than 1 MiB, not a settings file");
}

// Random bytes and random edits of a valid document either parse or throw
// InputError; nothing else (no crash, no other exception, no hang).
TEST(Yaml, ArbitraryBytesParseOrThrowInputError) {
  const std::string seed =
      "%YAML:1.0\n---\na: 1\nb: [1, 2,\n  3]\nc:\n  - x: 'q'\n    y: "
      "\"\\u00e9\"\n"
      "  - [a, {b: c}]\nm: !!opencv-matrix\n  rows: 1\n  cols: 1\n  data: "
      "[1]\n";
  const std::string alphabet = " \t\n\r:-[]{},#'\"!&*|>?%.\\abx01";
  std::mt19937 rng(12345);
  int parsed = 0, failed = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string text;
    if (iter % 4 == 0) {
      std::uniform_int_distribution<int> len(0, 200), byte(0, 255);
      const int l = len(rng);
      for (int i = 0; i < l; ++i) text += static_cast<char>(byte(rng));
    } else {
      text = seed;
      std::uniform_int_distribution<int> edits(1, 6);
      const int e = edits(rng);
      for (int k = 0; k < e; ++k) {
        std::uniform_int_distribution<size_t> pos(0, text.size());
        std::uniform_int_distribution<size_t> ch(0, alphabet.size() - 1);
        const size_t p = pos(rng);
        switch (rng() % 3) {
          case 0:
            text.insert(p, 1, alphabet[ch(rng)]);
            break;
          case 1:
            if (p < text.size()) text.erase(p, 1);
            break;
          default:
            if (p < text.size()) text[p] = alphabet[ch(rng)];
            break;
        }
      }
    }
    try {
      const YamlNode root = ParseYaml(text, "fuzz");
      ++parsed;
      // Accessors on whatever came out must not crash either.
      for (size_t i = 0; i < root.size(); ++i) {
        try {
          root[i].AsDouble();
        } catch (const InputError&) {
        }
      }
    } catch (const InputError&) {
      ++failed;
    }
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(failed, 0);
}

TEST(Yaml, QuoteForMessageIsOneShortLine) {
  EXPECT_EQ(QuoteForMessage("a\nb"), "'a\\x0ab'");
  const std::string q = QuoteForMessage(std::string(1000, 'x'));
  EXPECT_LT(q.size(), 100u);
  EXPECT_NE(q.find("..."), std::string::npos);
}

}  // namespace
}  // namespace slamdb
