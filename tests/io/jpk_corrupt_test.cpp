// Corrupt and lying JPK archives: truncated zips, corrupt or resized entries, headers that
// promise more than the data hold, zero-length data. Each must give a clear ParseError
// naming the file and the entry (or load with a warning), never a crash or a huge
// allocation. The inputs are real archives modified in memory / in a temp folder.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <regex>

#include <zip.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"
#include "io/zip.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::io::detail::FileData;

namespace {

struct Entry {
  std::string name, data;
};

fs::path jpk_file(const std::string& name) { return afm::test::real_file("jpk/" + name); }

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<Entry> entries_of(const fs::path& p) {
  const std::string bytes = read_bytes(p);
  afm::io::detail::ZipArchive z(bytes, p.string());
  std::vector<Entry> out;
  for (const auto& n : z.names()) out.push_back({n, z.read(n)});
  return out;
}

/// Writes the entries as a new zip (deflated, or stored when `store`).
fs::path write_zip(const fs::path& path, const std::vector<Entry>& entries, bool store = false) {
  int err = 0;
  zip_t* za = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (za == nullptr) throw std::runtime_error("zip_open failed");
  for (const auto& e : entries) {
    if (!e.name.empty() && e.name.back() == '/') {
      zip_dir_add(za, e.name.substr(0, e.name.size() - 1).c_str(), ZIP_FL_ENC_UTF_8);
      continue;
    }
    zip_source_t* src = zip_source_buffer(za, e.data.data(), e.data.size(), 0);
    const zip_int64_t idx = zip_file_add(za, e.name.c_str(), src, ZIP_FL_OVERWRITE);
    if (idx < 0) throw std::runtime_error("zip_file_add failed");
    zip_set_file_compression(za, static_cast<zip_uint64_t>(idx),
                             store ? ZIP_CM_STORE : ZIP_CM_DEFLATE, 0);
  }
  if (zip_close(za) != 0) throw std::runtime_error("zip_close failed");
  return path;
}

Entry* find_entry(std::vector<Entry>& es, const std::string& name) {
  for (auto& e : es)
    if (e.name == name) return &e;
  return nullptr;
}

void erase_entry(std::vector<Entry>& es, const std::string& name) {
  es.erase(std::remove_if(es.begin(), es.end(), [&](const Entry& e) { return e.name == name; }),
           es.end());
}

void replace_line(std::string& text, const std::string& key, const std::string& new_line) {
  std::regex re("(^|\n)" + std::regex_replace(key, std::regex(R"([.*+?^${}()|\[\]\\])"), R"(\$&)") +
                "=[^\n]*");
  std::string out = std::regex_replace(text, re, "$1" + new_line);
  ASSERT_NE(out, text) << key;
  text = out;
}

/// ParseError from reading every curve (opening included).
std::optional<afm::ParseError> parse_error(const fs::path& p) {
  try {
    afm::io::read_all(p);
  } catch (const afm::ParseError& e) {
    return e;
  }
  return std::nullopt;
}

std::shared_ptr<FileData> in_memory(std::string bytes) {
  auto fd = std::make_shared<FileData>();
  fd->path = "memory.jpk-force";
  fd->display = "memory.jpk-force";
  fd->bytes = std::move(bytes);
  return fd;
}

class JpkCorrupt : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = afm::test::temp_dir("jpk_corrupt"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_F(JpkCorrupt, TruncatedZipNamesTheFileAndNeverCrashes) {
  const std::string bytes = read_bytes(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
  ASSERT_GT(bytes.size(), 20000u);
  // Half an archive: the central directory is gone.
  const auto half = afm::test::temp_dir("jpk_corrupt") / "half.jpk-force";
  {
    std::ofstream(half, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  // Detected as JPK by its entry names even though the zip cannot be opened...
  try {
    afm::io::open(half);
    FAIL() << "opened a truncated archive";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.file(), half.string());
    EXPECT_NE(e.message().find("zip"), std::string::npos) << e.what();
  }
  // ...and every truncation, in memory, fails cleanly or loads.
  std::size_t errors = 0;
  for (std::size_t n = 1; n < bytes.size(); n += 613) {
    try {
      auto r = afm::io::detail::open_jpk(in_memory(bytes.substr(0, n)), {});
      while (r->next()) {
      }
    } catch (const afm::ParseError& e) {
      EXPECT_EQ(e.file(), "memory.jpk-force");
      ++errors;
    }
  }
  EXPECT_EQ(errors, (bytes.size() - 1 + 612) / 613);  // no prefix is a whole archive
}

TEST_F(JpkCorrupt, CorruptEntryDataNamesTheEntry) {
  auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
  const auto p = write_zip(dir_ / "c.jpk-force", es);
  std::string bytes = read_bytes(p);
  const std::string name = "segments/1/channels/vDeflection.dat";
  const auto at = bytes.find(name);  // the local header's name; the data follow it
  ASSERT_NE(at, std::string::npos);
  for (std::size_t k = 40; k < 60; ++k) bytes[at + name.size() + k] ^= 0x5A;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
  auto e = parse_error(p);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->where().entry, "entry " + name) << e->what();
  EXPECT_EQ(e->file(), p.string());
}

TEST_F(JpkCorrupt, WrongEntrySizeInTheCentralDirectoryNamesTheEntry) {
  auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
  const std::string name = "segments/0/channels/height.dat";
  for (const std::uint32_t claimed : {4000u + 999u, 1000u}) {
    SCOPED_TRACE(claimed);
    const auto p = write_zip(dir_ / "s.jpk-force", es, /*store=*/true);
    std::string bytes = read_bytes(p);
    // Central directory record: "PK\1\2", the uncompressed size at +24, the name at +46.
    std::size_t cd = bytes.find(std::string("PK\x01\x02", 4));
    bool patched = false;
    while (cd != std::string::npos) {
      std::uint16_t len = 0;
      std::memcpy(&len, &bytes[cd + 28], 2);
      if (bytes.compare(cd + 46, len, name) == 0) {
        std::memcpy(&bytes[cd + 24], &claimed, 4);
        patched = true;
      }
      cd = bytes.find(std::string("PK\x01\x02", 4), cd + 4);
    }
    ASSERT_TRUE(patched);
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
    auto e = parse_error(p);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + name) << e->what();
  }
}

TEST_F(JpkCorrupt, DeflatedEntryLyingAboutItsSizeOrCrcNamesTheEntry) {
  // Whole deflated entries are inflated by libdeflate (io/zip.cpp inflate_whole) and checked
  // against the central directory's size and CRC-32 (offsets +24 and +16 of its record).
  auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
  const std::string name = "segments/0/channels/height.dat";
  const std::uint32_t real = static_cast<std::uint32_t>(find_entry(es, name)->data.size());
  ASSERT_EQ(real, 4000u);  // 1000 samples of 4 bytes
  struct Case {
    std::size_t field;
    std::uint32_t value;
    std::string message;
  };
  const std::vector<Case> cases = {
      {24, real + 8, "zip: entry truncated: 4000 of 4008 bytes"},
      {24, 1000, "zip: entry holds more than the 1000 bytes its header states"},
      {16, 0x12345678, "zip: entry corrupt (CRC error)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.message);
    const auto p = write_zip(dir_ / "d.jpk-force", es);
    std::string bytes = read_bytes(p);
    std::size_t cd = bytes.find(std::string("PK\x01\x02", 4));
    bool patched = false;
    for (; cd != std::string::npos; cd = bytes.find(std::string("PK\x01\x02", 4), cd + 4)) {
      std::uint16_t len = 0, method = 0;
      std::memcpy(&len, &bytes[cd + 28], 2);
      std::memcpy(&method, &bytes[cd + 10], 2);
      if (bytes.compare(cd + 46, len, name) != 0) continue;
      ASSERT_EQ(method, 8);  // deflated
      std::memcpy(&bytes[cd + c.field], &c.value, 4);
      patched = true;
    }
    ASSERT_TRUE(patched);
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
    auto e = parse_error(p);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + name) << e->what();
    EXPECT_NE(std::string(e->what()).find(c.message), std::string::npos) << e->what();
  }
}

TEST_F(JpkCorrupt, HeaderPromisingMorePointsAndChannelsLoadsWithWarnings) {
  auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
  auto* h = find_entry(es, "segments/0/segment-header.properties");
  ASSERT_NE(h, nullptr);
  replace_line(h->data, "force-segment-header.num-points", "force-segment-header.num-points=5000");
  replace_line(h->data, "channels.list", "channels.list=height vDeflection strainGaugeHeight ghost");
  const auto p = write_zip(dir_ / "l.jpk-force", es);
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_EQ(c.segments[0].size(), 2000u);
  auto has = [&](const std::string& t) {
    return std::any_of(c.warnings.begin(), c.warnings.end(),
                       [&](const std::string& w) { return w.find(t) != std::string::npos; });
  };
  EXPECT_TRUE(has("segments/0/channels/vDeflection.dat has 2000 samples, header says 5000"));
  EXPECT_TRUE(has("channel ghost is listed but has no data"));
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], -5.145579192349918e-10);  // the data are still right
}

TEST_F(JpkCorrupt, ZeroLengthOrMissingDeflectionNamesTheEntry) {
  const std::string name = "segments/1/channels/vDeflection.dat";
  {
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    find_entry(es, name)->data.clear();
    auto e = parse_error(write_zip(dir_ / "z.jpk-force", es));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + name);
    EXPECT_NE(e->message().find("no samples"), std::string::npos) << e->what();
    EXPECT_NE(e->message().find("header says 2000 points"), std::string::npos) << e->what();
  }
  {
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    erase_entry(es, name);
    auto e = parse_error(write_zip(dir_ / "m.jpk-force", es));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + name) << e->what();
  }
  {
    // An odd byte count: whole samples are used, the rest is reported.
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    find_entry(es, name)->data.resize(3001);
    auto curves = afm::io::read_all(write_zip(dir_ / "o.jpk-force", es));
    EXPECT_EQ(curves.at(0).segments[1].size(), 1500u);
    EXPECT_TRUE(std::any_of(curves[0].warnings.begin(), curves[0].warnings.end(),
                            [](const std::string& w) { return w.find("1 trailing byte") != std::string::npos; }));
  }
}

TEST_F(JpkCorrupt, LyingCalibrationHeadersNameTheHeaderEntry) {
  const std::string header = "segments/0/segment-header.properties";
  {
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    replace_line(find_entry(es, header)->data, "channel.vDeflection.data.encoder.scaling.multiplier",
                 "channel.vDeflection.data.encoder.scaling.multiplier=abc");
    auto e = parse_error(write_zip(dir_ / "e.jpk-force", es));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + header);
    EXPECT_NE(e->message().find("encoder"), std::string::npos) << e->what();
  }
  {
    // A conversion chain that loops: nominal <- calibrated <- nominal.
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    replace_line(find_entry(es, header)->data,
                 "channel.height.conversion-set.conversion.nominal.base-calibration-slot",
                 "channel.height.conversion-set.conversion.nominal.base-calibration-slot=calibrated");
    auto e = parse_error(write_zip(dir_ / "loop.jpk-force", es));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + header);
    EXPECT_NE(e->message().find("loops"), std::string::npos) << e->what();
  }
  {
    auto es = entries_of(jpk_file("fmt-jpk-fd_spot3-0192.jpk-force"));
    replace_line(find_entry(es, header)->data, "channel.vDeflection.data.encoder.type",
                 "channel.vDeflection.data.encoder.type=signedquadruple");
    replace_line(find_entry(es, header)->data, "channel.vDeflection.data.type",
                 "channel.vDeflection.data.type=quadruple");
    auto e = parse_error(write_zip(dir_ / "t.jpk-force", es));
    ASSERT_TRUE(e);
    EXPECT_EQ(e->where().entry, "entry " + header);
    EXPECT_NE(e->message().find("not supported"), std::string::npos) << e->what();
  }
}

TEST_F(JpkCorrupt, ACorruptCurveInAMapDoesNotStopTheBatch) {
  auto es = entries_of(jpk_file("fmt-jpk-fd_map2x2_extracted.jpk-force-map"));
  const std::string gone = "index/1/segments/0/segment-header.properties";
  erase_entry(es, gone);
  find_entry(es, "index/2/segments/1/channels/vDeflection.dat")->data.clear();
  const auto p = write_zip(dir_ / "map.jpk-force-map", es);
  auto r = afm::io::open(p);
  ASSERT_EQ(*r->size_hint(), 4u);
  auto c0 = r->next();
  ASSERT_TRUE(c0);
  EXPECT_EQ(c0->meta.grid->index, 0u);
  try {
    r->next();
    FAIL() << "curve 1 has no segment header";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.where().entry, "entry " + gone);
    EXPECT_EQ(e.file(), p.string());
  }
  EXPECT_TRUE(r->can_continue());
  try {
    r->next();
    FAIL() << "curve 2 has an empty vDeflection";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.where().entry, "entry index/2/segments/1/channels/vDeflection.dat");
  }
  EXPECT_TRUE(r->can_continue());
  auto c3 = r->next();
  ASSERT_TRUE(c3);
  EXPECT_EQ(c3->meta.grid->index, 3u);
  EXPECT_DOUBLE_EQ(*c3->meta.spring_constant_N_per_m, 0.015481694150356324);
  EXPECT_FALSE(r->next());
}

TEST_F(JpkCorrupt, MapWithoutIndexHeaderLoadsWithoutPosition) {
  auto es = entries_of(jpk_file("fmt-jpk-fd_map2x2_extracted.jpk-force-map"));
  erase_entry(es, "index/3/header.properties");
  auto curves = afm::io::read_all(write_zip(dir_ / "nohdr.jpk-force-map", es));
  ASSERT_EQ(curves.size(), 4u);
  EXPECT_FALSE(curves[3].meta.grid->ix);
  EXPECT_EQ(curves[3].meta.grid->index, 3u);
  EXPECT_EQ(curves[3].segments[0].size(), 4141u);
  EXPECT_EQ(*curves[2].meta.grid->ix, 9u);
}

TEST_F(JpkCorrupt, ZipsThatAreNotJpkArchives) {
  const auto other = write_zip(dir_ / "other.zip", {{"readme.txt", "hello"}});
  EXPECT_THROW(afm::io::open(other), afm::UnsupportedFormat);
  afm::io::ReadOptions forced;
  forced.format = "jpk";
  try {
    afm::io::open(other, forced);
    FAIL();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.where().entry, "entry header.properties");
  }
  // A JPK header but no segments at all.
  const auto empty = write_zip(dir_ / "empty.jpk-force",
                               {{"header.properties", "type=force-scan-series\n"}});
  EXPECT_EQ(afm::io::detect_format(empty), "jpk");
  auto e = parse_error(empty);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message().find("no segments"), std::string::npos) << e->what();
  const auto emptymap = write_zip(dir_ / "empty.jpk-force-map",
                                  {{"header.properties", "type=force-scan-map\n"}});
  e = parse_error(emptymap);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message().find("no curves"), std::string::npos) << e->what();
}
