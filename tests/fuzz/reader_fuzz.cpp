// libFuzzer entry: the bytes go to one reader (AFM_FUZZ_FORMAT) as if read from a file.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "afm/error.hpp"
#include "io/format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace afm::io::detail;
  static const Format* format = [] {
    for (const auto& f : registry())
      if (f.name == AFM_FUZZ_FORMAT) return &f;
    return static_cast<const Format*>(nullptr);
  }();
  if (format == nullptr || size == 0) return 0;
  auto fd = std::make_shared<FileData>();
  fd->path = "fuzz-input";
  fd->display = "fuzz-input";
  fd->bytes.assign(reinterpret_cast<const char*>(data), size);
  try {
    afm::io::ReadOptions opts;
    auto reader = format->open(fd, opts);
    for (int i = 0; i < 100000; ++i) {
      try {
        auto c = reader->next();
        if (!c) break;
        for (std::size_t s = 0; s < c->segments.size(); ++s) {
          try {
            (void)c->force_N(s);
          } catch (const afm::Error&) {
          }
        }
      } catch (const afm::Error&) {
        if (!reader->can_continue()) break;
      }
    }
  } catch (const afm::Error&) {
  }
  return 0;
}
