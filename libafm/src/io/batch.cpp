#include "afm/batch.hpp"

#include <new>
#include <optional>

#include <fmt/format.h>

#include "afm/error.hpp"

namespace afm::io {

std::size_t read_all_curves(CurveReader& reader, const std::string& file,
                            const std::function<void(std::size_t, ForceCurve&)>& on_curve,
                            std::vector<FileError>& errors) {
  std::size_t index = 0;
  while (true) {
    std::optional<ForceCurve> c;
    try {
      c = reader.next();
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
      if (!reader.can_continue()) break;
      ++index;
      continue;
    }
    if (!c) break;
    on_curve(index, *c);
    ++index;
  }
  return index;
}

void for_each_curve(const std::vector<std::string>& files, const ReadOptions& options,
                    const std::function<void(const std::string&, std::size_t, ForceCurve&)>& on_curve,
                    std::vector<FileError>& errors) {
  for (const auto& file : files) {
    try {
      auto reader = open(file, options);
      read_all_curves(*reader, file, [&](std::size_t index, ForceCurve& c) {
        try {
          on_curve(file, index, c);
        } catch (const Error& e) {
          errors.push_back({file + (index > 0 ? fmt::format(" (curve {})", index) : ""), e.what()});
        }
      }, errors);
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    } catch (const std::bad_alloc&) {
      errors.push_back({file, "out of memory while reading"});
    }
  }
}

}  // namespace afm::io
