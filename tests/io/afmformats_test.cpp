// afmformats .tab and .h5 exports: oracle values from shared/data/real/SOURCES.md, the
// .tab cross-checked sample by sample against the .h5 (same curve), corrupt copies.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include <hdf5.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io_test_util.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::slurp;
using afm::test::parse_error_of;
using afm::test::real_file;

namespace {

const char* kH5 = "afmformats-export/fmt-hdf5-fd_version_0.13.3.h5";
const char* kTab = "afmformats-export/fmt-tab-fd_version_0.13.3.tab";
constexpr double kK = 0.02230065831827453;
constexpr double kSens = 9.120708714532604e-08;

std::vector<double> flat(const afm::ForceCurve& c, std::vector<double> afm::Segment::*field) {
  std::vector<double> out;
  for (const auto& s : c.segments) out.insert(out.end(), (s.*field).begin(), (s.*field).end());
  return out;
}

}  // namespace

TEST(AfmformatsH5, Oracles) {
  const auto p = real_file(kH5);
  EXPECT_EQ(afm::io::detect_format(p), "afmformats-h5");
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, kK);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, kSens);
  // The h5 holds the whole curve: 7796 points (its "point count" attribute says the same).
  EXPECT_EQ(c.total_points(), 7796u);
  EXPECT_EQ(c.meta.extra.at("afmformats.point count"), "7796");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, afm::SegmentKind::retract);
  const auto f = flat(c, &afm::Segment::deflection);
  EXPECT_NEAR(f[2000], -7.038311459845539e-10, 1e-12 * 7.038311459845539e-10);
  // Signs: afmformats heights grow away from the sample; z = -height (piezo).
  EXPECT_NEAR(c.segments[0].z_m[0], -4.8831676742721277e-05, 1e-18);
  EXPECT_NEAR(c.segments[0].height_measured_m[0], -6.6379894403380618e-05, 1e-18);
  EXPECT_GT(c.segments[0].z_m.back(), c.segments[0].z_m.front());  // approach moves toward the sample
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[2000], 1.0);
  EXPECT_EQ(c.meta.instrument, "JPK00758-CellHesion-200");
  EXPECT_EQ(c.meta.software, "JPK 5.0.76");
  EXPECT_EQ(c.meta.extra.at("exported_by"), "afmformats 0.13.3");
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 1.111934766493699e-05);
  EXPECT_DOUBLE_EQ(*c.meta.retract_velocity_m_per_s, 2.4999999999999998e-05);
  EXPECT_EQ(c.meta.extra.at("afmformats.imaging mode"), "force-distance");
  // A new spring constant rescales the stored forces.
  afm::io::ReadOptions o;
  o.overrides.spring_constant_N_per_m = 2 * kK;
  EXPECT_NEAR(flat(afm::io::read_all(p, o)[0], &afm::Segment::deflection)[2000], 2 * -7.038311459845539e-10,
              1e-12 * 1.4e-9);
}

TEST(AfmformatsTab, OraclesAndTheGluedFirstRow) {
  const auto p = real_file(kTab);
  EXPECT_EQ(afm::io::detect_format(p), "afmformats-tab");
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, kK);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, kSens);
  const auto f = flat(c, &afm::Segment::deflection);
  const auto t = flat(c, &afm::Segment::time_s);
  // The row glued to the column names ("...time-6.7744671e-10<TAB>...") is a real sample
  // (t = 1.1245 s, the h5's sample 2249): we keep it, afmformats drops it. So afmformats'
  // 4028 points and force[2000] = -6.7762282e-10 N are our 4029 points and force[2001].
  EXPECT_EQ(c.total_points(), 4029u);
  EXPECT_DOUBLE_EQ(f[0], -6.7744671e-10);
  EXPECT_DOUBLE_EQ(t[0], 1.1245);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[0], -3.7875836e-05);
  EXPECT_DOUBLE_EQ(c.segments[0].height_measured_m[0], -5.5198847e-05);
  EXPECT_NEAR(f[2001], -6.7762282e-10, 1e-12 * 6.7762282e-10);
  EXPECT_EQ(c.segments[0].size(), 3147u);
  EXPECT_EQ(c.segments[1].size(), 882u);
  EXPECT_EQ(c.meta.extra.at("exported_by"), "afmformats 0.13.3");

  // Cross-check against the h5 of the same curve: tab sample i is h5 sample 2249 + i.
  const auto h = afm::io::read_all(real_file(kH5))[0];
  const auto hf = flat(h, &afm::Segment::deflection);
  const auto ht = flat(h, &afm::Segment::time_s);
  const auto hz = flat(h, &afm::Segment::z_m);
  const auto z = flat(c, &afm::Segment::z_m);
  for (std::size_t i = 0; i < c.segments[0].size(); i += 97) {
    EXPECT_NEAR(t[i], ht[2249 + i], 1e-9) << i;
    EXPECT_NEAR(f[i], hf[2249 + i], 1e-7 * std::fabs(hf[2249 + i])) << i;
    EXPECT_NEAR(z[i], hz[2249 + i], 1e-7 * std::fabs(hz[2249 + i])) << i;
  }
}

TEST(AfmformatsTab, BadInputGivesParseErrorsWithLocation) {
  const std::string text = slurp(real_file(kTab));
  const auto dir = afm::test::temp_dir("aftab");
  {  // truncated inside the row of line 1000
    std::size_t pos = 0;
    for (int i = 0; i < 999; ++i) pos = text.find('\n', pos) + 1;
    afm::test::write_file(dir / "trunc.tab", text.substr(0, text.find('\t', pos)));
    const std::string e = parse_error_of(dir / "trunc.tab");
    EXPECT_NE(e.find("line 1000"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated last row"), std::string::npos) << e;
  }
  {  // a bad cell on line 27 (the first row after the glued one), column 3
    std::string bad = text;
    const auto at = bad.find("3.7871432e-05");
    bad.replace(at, 13, "3.7871432e-0x");
    afm::test::write_file(dir / "cell.tab", bad);
    const std::string e = parse_error_of(dir / "cell.tab");
    EXPECT_NE(e.find("line 27, column 3"), std::string::npos) << e;
    EXPECT_NE(e.find("height (piezo)"), std::string::npos) << e;
  }
  {  // a force of 1e300 N: it would overflow in any unit conversion (1e300 N in nN)
    std::string bad = text;
    const auto at = bad.find("3.7871432e-05");
    const auto row = bad.rfind('\n', at) + 1;  // force is the first cell of the row
    bad.replace(row, bad.find('\t', row) - row, "1e300");
    afm::test::write_file(dir / "huge.tab", bad);
    auto reader = afm::io::open(dir / "huge.tab");
    std::string e;
    try {
      (void)reader->next();
    } catch (const afm::ParseError& x) {
      e = x.what();
    }
    EXPECT_NE(e.find("curve 0, segment 0 (segment 0), sample 1"), std::string::npos) << e;
    EXPECT_NE(e.find("deflection is 1e+300"), std::string::npos) << e;
    EXPECT_NE(e.find("overflows in a unit conversion"), std::string::npos) << e;
    // A single-curve file: nothing left to read after the refused curve.
    EXPECT_FALSE(reader->can_continue());
  }
  {  // no force column
    std::string bad = text;
    bad.replace(bad.find("# force\t"), 8, "# forse\t");
    afm::test::write_file(dir / "cols.tab", bad);
    const std::string e = parse_error_of(dir / "cols.tab");
    EXPECT_NE(e.find("no 'force' column"), std::string::npos) << e;
  }
  {  // broken JSON
    std::string bad = text;
    bad.replace(bad.find("\"duration\": 2.014,"), 18, "\"duration\": 2.014 ");
    afm::test::write_file(dir / "json.tab", bad);
    const std::string e = parse_error_of(dir / "json.tab");
    EXPECT_NE(e.find("line 3"), std::string::npos) << e;
    EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(AfmformatsH5, CorruptFilesGiveParseErrors) {
  const std::string bytes = slurp(real_file(kH5));
  const auto dir = afm::test::temp_dir("afh5");
  // Truncated at several places: a ParseError naming the file, never a crash.
  for (std::size_t cut : {std::size_t{8}, std::size_t{100}, std::size_t{2048}, bytes.size() / 2,
                          bytes.size() - 100}) {
    afm::test::write_file(dir / "trunc.h5", bytes.substr(0, cut));
    const std::string e = parse_error_of(dir / "trunc.h5");
    EXPECT_NE(e.find("trunc.h5"), std::string::npos) << cut << ": " << e;
    EXPECT_NE(e.find("afmformats HDF5 reader"), std::string::npos) << cut << ": " << e;
  }
  // A valid HDF5 file that is not an afmformats export.
  {
    const auto path = dir / "other.h5";
    hid_t f = H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    hsize_t n = 3;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t d = H5Dcreate2(f, "data", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const double v[3] = {1, 2, 3};
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Sclose(space);
    H5Fclose(f);
    const std::string e = parse_error_of(path);
    EXPECT_NE(e.find("not an afmformats export"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(Afmformats, ConvertToNativeAndBack) {
  const auto dir = afm::test::temp_dir("af-conv");
  const auto out = dir / "h5.csv";
  const auto r = afm::test::run_afm("convert '" + real_file(kH5).string() + "' -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto back = afm::io::read_all(out)[0];
  EXPECT_NEAR(*back.meta.spring_constant_N_per_m, kK, 1e-9 * kK);
  EXPECT_NEAR(*back.meta.deflection_sensitivity_m_per_V, kSens, 1e-9 * kSens);
  EXPECT_EQ(back.total_points(), 7796u);
  EXPECT_NEAR(flat(back, &afm::Segment::deflection)[2000], -7.038311459845539e-10, 1e-9 * 7.04e-10);
  fs::remove_all(dir);
}

TEST(Afmformats, InspectBothExports) {
  const auto r = afm::test::run_afm("inspect --json '" + real_file(kH5).string() + "' '" +
                                    real_file(kTab).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"format\": \"afmformats-h5\""), std::string::npos);
  EXPECT_NE(r.out.find("\"format\": \"afmformats-tab\""), std::string::npos);
  EXPECT_NE(r.out.find("\"points\": 5396"), std::string::npos) << r.out.substr(0, 1500);
  EXPECT_NE(r.out.find("\"points\": 3147"), std::string::npos);
}

TEST(AfmformatsH5, FuzzRegressionLyingGlobalHeapObjectSize) {
  // Found by fuzz_afmformats-h5: the global heap object holding the string "0.13.3" was
  // made to claim 2097158 bytes; libhdf5 1.10 then copied past its 4096-byte collection
  // (ASan: memcpy-param-overlap in H5HG_read). Rebuilt here from the real file.
  std::string bytes = slurp(real_file(kH5));
  const auto gcol = bytes.find("GCOL");
  ASSERT_EQ(gcol, 2048u);
  // Collection header 16 bytes; object 1 ("afmformats", 10 bytes) takes 16 + 16; object 2's
  // size field is 8 bytes into its header.
  const std::size_t size_at = gcol + 16 + 32 + 8;
  ASSERT_EQ(bytes[size_at], 6);  // "0.13.3"
  bytes[size_at + 2] = 0x20;     // 6 -> 0x200006
  const auto dir = afm::test::temp_dir("afh5-heap");
  afm::test::write_file(dir / "heap.h5", bytes);
  const std::string e = parse_error_of(dir / "heap.h5");
  EXPECT_NE(e.find("corrupt global heap: object 2 claims 2097158 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 2104"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionCorruptAttributeMessage) {
  // Found by fuzz_afmformats-h5 (minimised to one byte): with byte 188269 set to 0xff,
  // libhdf5 1.10 dereferences NULL in H5A__close while iterating group /0's attributes
  // (under ASan; a release build reports a bad attribute message). The byte is the high
  // byte of an attribute message's datatype size (message at 188264, sizes at +2..+7): the
  // structure check refuses it before libhdf5 sees the file.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 188269u);
  bytes[188269] = static_cast<char>(0xff);
  const auto dir = afm::test::temp_dir("afh5-attr");
  afm::test::write_file(dir / "attr.h5", bytes);
  const std::string e = parse_error_of(dir / "attr.h5");
  EXPECT_NE(e.find("attr.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("afmformats HDF5 reader: corrupt HDF5 structure"), std::string::npos) << e;
  EXPECT_NE(e.find("/0: attribute message"), std::string::npos) << e;
  EXPECT_NE(e.find("do not fit its 64 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 188266"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionFillValueMessageOfVersion0) {
  // Found by fuzz_afmformats-h5 (minimised to one byte): byte 68423 is the version (2) of
  // dataset 'height (piezo)''s fill value message; set to 0, libhdf5 1.10 fails in
  // H5Dopen2 ("bad version number for fill value message") and leaks 128 bytes it had
  // allocated under H5D__layout_oh_read (LeakSanitizer). The structure check refuses the
  // version before libhdf5 sees the file.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 68423u);
  ASSERT_EQ(bytes[68423], 2);
  bytes[68423] = 0;
  const auto dir = afm::test::temp_dir("afh5-fill");
  afm::test::write_file(dir / "fill.h5", bytes);
  const std::string e = parse_error_of(dir / "fill.h5");
  EXPECT_NE(e.find("fill.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("afmformats HDF5 reader: corrupt HDF5 structure"), std::string::npos) << e;
  EXPECT_NE(e.find("/0/height (piezo): fill value message version 0, expected 1 to 3"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 68423"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionAttributeNameSizeLongerThanTheName) {
  // Found by fuzz_afmformats-h5 (minimised to one byte): byte 187674 is the name size (11,
  // "position x" + NUL) of an attribute message of group /0 (message at 187672); set to 13,
  // the name still fits its 16 padded bytes, but libhdf5 1.10 then dereferences NULL in
  // H5A__close while iterating the attributes (SIGSEGV also in a release build).
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 187674u);
  ASSERT_EQ(bytes[187674], 11);
  ASSERT_EQ(bytes.substr(187680, 11), std::string("position x\0", 11));
  bytes[187674] = 13;
  const auto dir = afm::test::temp_dir("afh5-name");
  afm::test::write_file(dir / "name.h5", bytes);
  const std::string e = parse_error_of(dir / "name.h5");
  EXPECT_NE(e.find("name.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("/0: attribute name of 11 bytes stored with a size of 13"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 187674"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionDatasetWithoutLayoutMessage) {
  // Found by fuzz_afmformats-h5: bytes 9104-9105 are the type (0x0008, data layout) of a
  // message of dataset /0/height (measured); made 0xfff1, libhdf5 1.10 fails in H5Dopen2
  // ("message type not found") and leaks 128 bytes (LeakSanitizer).
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 9105u);
  ASSERT_EQ(bytes[9104], 8);
  ASSERT_EQ(bytes[9105], 0);
  bytes[9104] = static_cast<char>(0xf1);
  bytes[9105] = static_cast<char>(0xff);
  const auto dir = afm::test::temp_dir("afh5-layout");
  afm::test::write_file(dir / "layout.h5", bytes);
  const std::string e = parse_error_of(dir / "layout.h5");
  EXPECT_NE(e.find("layout.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("/0/height (measured): a dataset (dataspace and datatype messages) without a data layout message"),
            std::string::npos)
      << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionVlenBaseTypeOfThousandsOfBits) {
  // Found by fuzz_afmformats-h5 (a 20 s timeout): the root group's attributes are
  // variable-length strings whose base type (a 1-byte character, datatype at byte 864) has
  // a precision of 8 bits at bytes 874-875. Set to 65535 bits, libhdf5 1.10 converts each
  // character bit by bit (H5T__bit_find) and took 40 s of CPU on this 200 kB file. The
  // structure check refuses a numeric type whose bits do not fit its size.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 876u);
  ASSERT_EQ(bytes[856] & 0x0F, 9);  // variable-length datatype
  ASSERT_EQ(bytes[874], 8);
  ASSERT_EQ(bytes[875], 0);
  bytes[874] = static_cast<char>(0xFF);
  bytes[875] = static_cast<char>(0xFF);
  const auto dir = afm::test::temp_dir("afh5-vlen");
  afm::test::write_file(dir / "vlen.h5", bytes);
  const std::string e = parse_error_of(dir / "vlen.h5");
  EXPECT_NE(e.find("vlen.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("root group attribute: numeric datatype of 1 bytes with 65535 bits"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 868"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionVlenReferenceToAMissingHeapObject) {
  // Found by fuzz_afmformats-h5 (SEGV in H5HG_read): the root group's first string
  // attribute is a vlen reference at byte 976 (length 6, global heap at byte 2048, object
  // index 2 at bytes 988-991). With the index's top byte set to 8 (object 134217730),
  // libhdf5 1.10 reads past the collection's object table. The structure check refuses a
  // reference to an object that the collection does not hold.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 2052u);
  ASSERT_EQ(bytes.substr(2048, 4), "GCOL");
  ASSERT_EQ(bytes[976], 6);
  ASSERT_EQ(bytes[988], 2);
  ASSERT_EQ(bytes[991], 0);
  bytes[991] = 8;
  const auto dir = afm::test::temp_dir("afh5-vref");
  afm::test::write_file(dir / "vref.h5", bytes);
  const std::string e = parse_error_of(dir / "vref.h5");
  EXPECT_NE(e.find("vref.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("root group: attribute element 0 refers to object 134217730 of a global heap at byte 2048"),
            std::string::npos) << e;
  EXPECT_NE(e.find("byte 980"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionLocalHeapFreeListLoop) {
  // Found by fuzz_afmformats-h5 (out of memory, > 8 GB in H5HL__fl_deserialize): the root
  // group's local heap is at byte 680 (data segment of 88 bytes at byte 712, free list
  // head at offset 16). The free block at offset 16 (byte 728) ends the list with the
  // value 1; set to 16 it points to itself and libhdf5 1.10 allocates a list node per
  // turn of the loop. The structure check walks the free list and refuses the loop.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 800u);
  ASSERT_EQ(bytes.substr(680, 4), "HEAP");
  ASSERT_EQ(bytes[688], 88);   // data segment size
  ASSERT_EQ(bytes[696], 16);   // free list head
  ASSERT_EQ(bytes[704], '\xc8');  // data segment address 712
  ASSERT_EQ(bytes[728], 1);    // next free block: none
  bytes[728] = 16;
  const auto dir = afm::test::temp_dir("afh5-lheap");
  afm::test::write_file(dir / "lheap.h5", bytes);
  const std::string e = parse_error_of(dir / "lheap.h5");
  EXPECT_NE(e.find("lheap.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("root group: local heap free list returns to offset 16 (a loop)"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 728"), std::string::npos) << e;
  // A free block larger than what is left of the data segment (72 bytes from offset 16).
  bytes[728] = 1;
  bytes[736] = 73;
  afm::test::write_file(dir / "lheap.h5", bytes);
  const std::string e2 = parse_error_of(dir / "lheap.h5");
  EXPECT_NE(e2.find("root group: local heap free block at offset 16 claims 73 bytes (16 to 72 fit)"),
            std::string::npos) << e2;
  EXPECT_NE(e2.find("byte 736"), std::string::npos) << e2;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, FuzzRegressionFilterPipelineFlagsAndClientData) {
  // Found by fuzz_afmformats-h5 (libhdf5 lost a 56-byte block): the filter pipeline
  // message of "/0/height (measured)" (56 bytes at byte 9048, version 1) holds deflate and
  // fletcher32; fletcher32's flags are at bytes 9084-9085 and its client data count at
  // 9086-9087 (both 0). The mutant had flags 0xfff6 and 65535 values. The structure check
  // refuses reserved flag bits and client data that do not fit the message.
  const std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 9104u);
  ASSERT_EQ(bytes.substr(9040, 2), std::string("\x0b\0", 2));  // message type 0x000B
  ASSERT_EQ(bytes[9042], 56);
  ASSERT_EQ(bytes.substr(9080, 4), std::string("\x03\0\x10\0", 4));  // id 3, name of 16 bytes
  ASSERT_EQ(bytes.substr(9084, 4), std::string(4, '\0'));
  ASSERT_EQ(bytes.substr(9088, 10), "fletcher32");
  const auto dir = afm::test::temp_dir("afh5-pline");
  std::string flags = bytes;
  flags[9084] = '\xf6';
  flags[9085] = '\xff';
  afm::test::write_file(dir / "pline.h5", flags);
  const std::string e = parse_error_of(dir / "pline.h5");
  EXPECT_NE(e.find("pline.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 9084"), std::string::npos) << e;
  EXPECT_NE(e.find("/0/height (measured): filter 1 (id 3) has flags 0xfff6, only bit 0 is defined"),
            std::string::npos) << e;
  std::string values = bytes;
  values[9086] = '\xff';
  values[9087] = '\xff';
  afm::test::write_file(dir / "pline.h5", values);
  const std::string e2 = parse_error_of(dir / "pline.h5");
  EXPECT_NE(e2.find("byte 9086"), std::string::npos) << e2;
  EXPECT_NE(e2.find("filter 1 (id 3) claims 65535 client data values, 0 bytes are left in its message"),
            std::string::npos) << e2;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, StructureCheckAcceptsWhatLibhdf5Writes) {
  // libhdf5 itself (not libafm) writes a group of 600 subgroups, a multi-level B-tree by
  // the default internal node K of 16, then removes every third one, which leaves free
  // blocks in the local heap. The structure check must pass it: the error is the layout's.
  const auto dir = afm::test::temp_dir("afh5-many");
  const auto path = dir / "many.h5";
  hid_t f = H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (int i = 0; i < 600; ++i) {
    const std::string name = "group-with-a-long-name-" + std::to_string(i);
    hid_t g = H5Gcreate2(f, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(g, 0);
    H5Gclose(g);
  }
  for (int i = 0; i < 600; i += 3) H5Ldelete(f, ("group-with-a-long-name-" + std::to_string(i)).c_str(), H5P_DEFAULT);
  H5Fclose(f);
  const std::string bytes = slurp(path);
  // The file holds what the test is about: a B-tree node above level 0, a local heap with
  // a free list (head not 1, the end mark).
  bool upper_level = false, free_list = false;
  for (auto p = bytes.find("TREE"); p != std::string::npos; p = bytes.find("TREE", p + 1))
    upper_level = upper_level || (bytes[p + 4] == 0 && bytes[p + 5] > 0);
  for (auto p = bytes.find("HEAP"); p != std::string::npos; p = bytes.find("HEAP", p + 1))
    free_list = free_list || bytes.substr(p + 16, 8) != std::string("\x01\0\0\0\0\0\0\0", 8);
  EXPECT_TRUE(upper_level);
  EXPECT_TRUE(free_list);
  const std::string e = parse_error_of(path);
  EXPECT_EQ(e.find("corrupt HDF5 structure"), std::string::npos) << e;
  EXPECT_NE(e.find("not an afmformats export"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, SymbolTableNodeWithMoreThan2KEntries) {
  // The superblock's group leaf node K is 4 (bytes 16-17), so a symbol table node holds at
  // most 8 entries (HDF5 File Format Specification III.B). Group "0"'s node at byte 6416
  // holds 5; claiming 9 is refused before libhdf5 reads past the node's entries.
  std::string bytes = slurp(real_file(kH5));
  ASSERT_GT(bytes.size(), 6424u);
  ASSERT_EQ(bytes[16], 4);
  ASSERT_EQ(bytes.substr(6416, 4), "SNOD");
  ASSERT_EQ(bytes[6422], 5);
  bytes[6422] = 9;
  const auto dir = afm::test::temp_dir("afh5-snod");
  afm::test::write_file(dir / "snod.h5", bytes);
  const std::string e = parse_error_of(dir / "snod.h5");
  EXPECT_NE(e.find("snod.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("symbol table node with 9 entries, at most 2K = 8"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 6422"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmformatsH5, ReadFromSeveralThreadsAtOnce) {
  // libafm reads HDF5 in process (no fork): an embedding program may read .h5 files from
  // several threads. Each thread reads the file 5 times and must see the oracle values.
  const auto p = real_file(kH5);
  constexpr int kThreads = 4;
  std::vector<int> good(kThreads, 0);
  std::vector<std::string> failure(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      try {
        for (int k = 0; k < 5; ++k) {
          const auto curves = afm::io::read_all(p);
          if (curves.size() == 1 && curves[0].total_points() == 7796u &&
              curves[0].meta.spring_constant_N_per_m == kK &&
              curves[0].segments[0].z_m[0] == -4.8831676742721277e-05)
            ++good[static_cast<std::size_t>(t)];
        }
      } catch (const std::exception& e) {
        failure[static_cast<std::size_t>(t)] = e.what();
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(good[static_cast<std::size_t>(t)], 5) << "thread " << t << ": " << failure[static_cast<std::size_t>(t)];
  }
}
