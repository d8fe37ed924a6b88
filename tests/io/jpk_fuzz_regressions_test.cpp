// Replays the inputs the jpk fuzz target crashed on (tests/fuzz/regressions/jpk/) through
// the reader the way the fuzzer does: any afm::Error is fine, a crash or sanitizer report
// is the bug coming back. crash-dc6ac788...: a QI map whose index folder has no segments
// (segs.front() on an empty list); it must now fail that curve with a ParseError.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "afm/error.hpp"
#include "io/format.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

TEST(JpkFuzzRegressions, EveryKeptInputIsHandled) {
  const fs::path dir = afm::test::source_dir() / "tests" / "fuzz" / "regressions" / "jpk";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  for (const auto& f : files) {
    SCOPED_TRACE(f.filename().string());
    std::ifstream in(f, std::ios::binary);
    auto fd = std::make_shared<afm::io::detail::FileData>();
    fd->path = f;
    fd->display = f.filename().string();
    fd->bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    std::size_t curves = 0, errors = 0;
    try {
      auto reader = afm::io::detail::open_jpk(fd, {});
      for (int i = 0; i < 100000; ++i) {
        try {
          auto c = reader->next();
          if (!c) break;
          ++curves;
          for (std::size_t s = 0; s < c->segments.size(); ++s) {
            try {
              (void)c->force_N(s);
            } catch (const afm::MissingMetadata&) {
            }
          }
        } catch (const afm::ParseError& e) {
          ++errors;
          EXPECT_EQ(e.file(), fd->display);
          if (!reader->can_continue()) break;
        }
      }
    } catch (const afm::ParseError& e) {
      ++errors;
      EXPECT_EQ(e.file(), fd->display);
    }
    EXPECT_GT(errors, 0u) << "a corrupt input loaded without any error";
  }
}
