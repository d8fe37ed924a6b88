// Internal: the format registry. Each reader provides a probe (how sure it is that the
// bytes are its format) and an opener.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "core/text.hpp"

namespace afm::io::detail {

/// A file's bytes, decompressed when the file was gzip. For folders, bytes is empty.
struct FileData {
  std::filesystem::path path;
  std::string display;  ///< the path as the user gave it, for messages
  std::string bytes;
  bool gzip = false;
  bool is_directory = false;
  std::uint64_t max_unpacked = kDefaultMaxUnpackedBytes;  ///< ReadOptions::max_unpacked_bytes
  std::string_view view() const { return bytes; }
};

struct Format {
  std::string name;
  std::string description;
  /// 0: not this format; higher: more certain (100 = magic bytes matched).
  std::function<int(const FileData&)> probe;
  std::function<std::unique_ptr<CurveReader>(std::shared_ptr<const FileData>, const ReadOptions&)>
      open;
};

/// The registry, in priority order for equal scores.
const std::vector<Format>& registry();

/// Loads a file whole (gunzipping .gz content, at most `max_unpacked` bytes of it); throws
/// ParseError naming the path.
std::shared_ptr<FileData> load_file(const std::filesystem::path& path,
                                    std::uint64_t max_unpacked = kDefaultMaxUnpackedBytes);

/// The largest magnitude a value may have in SI units: it stays finite in every unit libafm
/// reads or writes, down to the femto prefix (fm, fN): DBL_MAX * 1e-15 (about 1.8e293).
/// A bigger value would overflow to infinity in a unit conversion (1e300 m in nm).
inline constexpr double kMaxSiMagnitude = 1.7976931348623157e308 * 1e-15;

using text::throw_unpacked_limit;  // core/text.hpp

/// A reader over curves already parsed.
class VectorReader : public CurveReader {
 public:
  VectorReader(std::string format, std::vector<ForceCurve> curves, const ReadOptions& opts);
  std::optional<ForceCurve> next() override;
  std::optional<std::size_t> size_hint() const override { return curves_.size(); }
  std::string format() const override { return format_; }

 private:
  std::string format_;
  std::vector<ForceCurve> curves_;
  std::size_t pos_ = 0;
};

// Openers of the formats in this library (one per reader source file).
std::unique_ptr<CurveReader> open_native(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_native(const FileData&);
std::unique_ptr<CurveReader> open_jpk_text(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_jpk_text(const FileData&);
std::unique_ptr<CurveReader> open_nanoscope_text(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_nanoscope_text(const FileData&);
std::unique_ptr<CurveReader> open_delimited(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_delimited(const FileData&);
std::unique_ptr<CurveReader> open_ibw(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_ibw(const FileData&);
std::unique_ptr<CurveReader> open_nanoscope(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_nanoscope(const FileData&);
std::unique_ptr<CurveReader> open_park_tiff(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_park_tiff(const FileData&);
std::unique_ptr<CurveReader> open_afm_workshop(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_afm_workshop(const FileData&);
std::unique_ptr<CurveReader> open_afm_workshop_map(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_afm_workshop_map(const FileData&);
std::unique_ptr<CurveReader> open_ntmdt_text(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_ntmdt_text(const FileData&);
std::unique_ptr<CurveReader> open_chiaro(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_chiaro(const FileData&);
std::unique_ptr<CurveReader> open_afmformats_tab(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_afmformats_tab(const FileData&);
std::unique_ptr<CurveReader> open_afmformats_h5(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_afmformats_h5(const FileData&);
std::unique_ptr<CurveReader> open_jpk(std::shared_ptr<const FileData>, const ReadOptions&);
int probe_jpk(const FileData&);

/// Writes a file through a stream writer (write(std::ostream&)); throws afm::Error naming
/// the file when it cannot be opened or the writing fails. Shared by the curve writers.
template <class Write>
void write_file(const std::filesystem::path& path, Write&& write) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error("cannot write " + path.string());
  write(static_cast<std::ostream&>(f));
  if (!f) throw Error("error while writing " + path.string());
}

}  // namespace afm::io::detail
