// The Java-properties parser and the lcd-info reference view used by the JPK reader.
#include <gtest/gtest.h>

#include <cmath>

#include "afm/error.hpp"
#include "io/jpk_properties.hpp"

using afm::io::detail::JavaProperties;
using afm::io::detail::parse_java_double;
using afm::io::detail::PropertyView;

namespace {
JavaProperties parse(std::string_view text) { return JavaProperties::parse(text, "f.jpk", "h.properties"); }
std::string get(const JavaProperties& p, std::string_view key) {
  const auto* v = p.find(key);
  return v == nullptr ? std::string("<absent>") : *v;
}
}  // namespace

TEST(JavaProperties, SeparatorsCommentsAndBlankLines) {
  auto p = parse("#Thu Mar 31 17:51:15 CEST 2016\n"
                 "! another comment\n"
                 "\n"
                 "   \n"
                 "a=1\n"
                 "b = two words \n"
                 "c:3\n"
                 "d 4\n"
                 "  e\t=\t5\n"
                 "empty=\n"
                 "lonely\n"
                 "dup=first\n"
                 "dup=second\n");
  EXPECT_EQ(get(p, "a"), "1");
  EXPECT_EQ(get(p, "b"), "two words ");  // trailing blanks belong to the value (as in Java)
  EXPECT_EQ(get(p, "c"), "3");
  EXPECT_EQ(get(p, "d"), "4");
  EXPECT_EQ(get(p, "e"), "5");
  EXPECT_EQ(get(p, "empty"), "");
  EXPECT_EQ(get(p, "lonely"), "");
  EXPECT_EQ(get(p, "dup"), "second");
  EXPECT_EQ(get(p, "#Thu"), "<absent>");
  EXPECT_EQ(p.size(), 8u);
}

TEST(JavaProperties, EscapesAsJpkWritesThem) {
  auto p = parse("force-segment-header.time-stamp=2014-12-11 18\\:19\\:01.194 +0100\n"
                 "desc=15\\u00B5m internal Z Scanner\n"
                 "suffix=\\\\u0020(1)\n"
                 "tabbed=a\\tb\\nc\n"
                 "key\\ with\\ blanks\\:and\\=signs=v\n"
                 "upper=\\u00b5\\u00C4\n"
                 "other=\\q\\#\n");
  EXPECT_EQ(get(p, "force-segment-header.time-stamp"), "2014-12-11 18:19:01.194 +0100");
  EXPECT_EQ(get(p, "desc"), "15\xC2\xB5m internal Z Scanner");  // U+00B5 as UTF-8
  EXPECT_EQ(get(p, "suffix"), "\\u0020(1)");  // an escaped backslash, not a \u escape
  EXPECT_EQ(get(p, "tabbed"), "a\tb\nc");
  EXPECT_EQ(get(p, "key with blanks:and=signs"), "v");
  EXPECT_EQ(get(p, "upper"), "\xC2\xB5\xC3\x84");
  EXPECT_EQ(get(p, "other"), "q#");
}

TEST(JavaProperties, RawLatin1BytesBecomeUtf8) {
  auto p = parse("unit=\xB5m\nutf8=\xC2\xB5m\n");
  EXPECT_EQ(get(p, "unit"), "\xC2\xB5m");  // ISO-8859-1 0xB5 is µ
  EXPECT_EQ(get(p, "utf8"), "\xC2\xB5m");  // already UTF-8: kept
}

TEST(JavaProperties, LineContinuationsAndLineEnds) {
  auto p = parse("list=height \\\n     vDeflection \\\r\n\tstrainGaugeHeight\r\n"
                 "even=ends with a backslash\\\\\n"
                 "next=1\r"
                 "last=x\\");
  EXPECT_EQ(get(p, "list"), "height vDeflection strainGaugeHeight");
  EXPECT_EQ(get(p, "even"), "ends with a backslash\\");
  EXPECT_EQ(get(p, "next"), "1");
  EXPECT_EQ(get(p, "last"), "x");
}

TEST(JavaProperties, SurrogatePairsAndLoneSurrogates) {
  auto p = parse("pair=\\uD83D\\uDE00\nlone=\\uD83Dx\n");
  EXPECT_EQ(get(p, "pair"), "\xF0\x9F\x98\x80");  // U+1F600
  EXPECT_EQ(get(p, "lone"), "\xEF\xBF\xBDx");     // U+FFFD, then x
}

TEST(JavaProperties, MalformedUnicodeEscapeNamesEntryAndLine) {
  try {
    parse("a=1\nb=2\nbad=\\u12G4\n");
    FAIL() << "no error";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.file(), "f.jpk");
    EXPECT_EQ(e.where().entry, "entry h.properties");
    EXPECT_EQ(e.where().line, 3u);
    EXPECT_NE(std::string(e.what()).find("\\uXXXX"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse("short=\\u00B"), afm::ParseError);
}

TEST(PropertyView, ResolvesStarReferencesIntoSharedData) {
  auto local = parse("channel.height.lcd-info.*=0\n"
                     "channel.height.data.num-points=12030\n"
                     "channel.vDeflection.lcd-info.*=1\n"
                     "channel.vDeflection.encoder.scaling.offset=-7\n"
                     "force-segment-header.force-segment-header-info.*=1\n"
                     "force-segment-header.num-points=4\n");
  auto shared = parse("lcd-info.0.encoder.scaling.multiplier=2.5\n"
                      "lcd-info.1.encoder.scaling.multiplier=3.5\n"
                      "lcd-info.1.encoder.scaling.offset=0.5\n"
                      "force-segment-header-info.1.settings.style=retract\n"
                      "force-segment-header-info.0.settings.style=extend\n");
  PropertyView v(&local, &shared);
  EXPECT_EQ(v.text("channel.height.encoder.scaling.multiplier"), "2.5");
  EXPECT_EQ(v.text("channel.vDeflection.encoder.scaling.multiplier"), "3.5");
  EXPECT_EQ(v.text("channel.vDeflection.encoder.scaling.offset"), "-7");  // local wins
  EXPECT_EQ(v.text("channel.height.data.num-points"), "12030");
  EXPECT_EQ(v.text("force-segment-header.settings.style"), "retract");
  EXPECT_EQ(*v.integer("force-segment-header.num-points"), 4);
  EXPECT_EQ(v.find("channel.error.encoder.scaling.multiplier"), nullptr);
  EXPECT_DOUBLE_EQ(*v.number("channel.height.encoder.scaling.multiplier"), 2.5);
  PropertyView no_shared(&local, nullptr);
  EXPECT_EQ(no_shared.find("channel.height.encoder.scaling.multiplier"), nullptr);
}

TEST(PropertyView, NumbersInJavaSpelling) {
  EXPECT_DOUBLE_EQ(*parse_java_double("1.0E-4"), 1e-4);
  EXPECT_DOUBLE_EQ(*parse_java_double("-1.6666666666666667E-5"), -1.6666666666666667e-5);
  EXPECT_DOUBLE_EQ(*parse_java_double(" 0.043493666407368466 "), 0.043493666407368466);
  EXPECT_TRUE(std::isnan(*parse_java_double("NaN")));
  EXPECT_EQ(*parse_java_double("-Infinity"), -HUGE_VAL);
  EXPECT_FALSE(parse_java_double("1.0.0"));
  EXPECT_FALSE(parse_java_double("twelve"));
  EXPECT_FALSE(parse_java_double(""));
  auto p = parse("n=-3\nm=12x\nk=7\n");
  PropertyView v(&p, nullptr);
  EXPECT_FALSE(v.integer("n"));  // negative counts are refused
  EXPECT_FALSE(v.integer("m"));
  EXPECT_EQ(*v.integer("k"), 7);
}
