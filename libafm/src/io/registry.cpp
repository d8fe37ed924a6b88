// The format registry, file loading (with gzip), detection and the public read API.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include <cmath>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/utf8.hpp"
#include "io/format.hpp"
#include "core/text.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

const std::vector<Format>& registry() {
  // Add a format: one line here, its probe and opener in its own source file.
  static const std::vector<Format> formats = {
      {"native", "libafm native curve text (# afm-curve: 1)", probe_native, open_native},
      {"jpk-text", "JPK Data Processing TEXT EXPORT (.txt, .txt.gz)", probe_jpk_text, open_jpk_text},
      {"nanoscope-text", "Bruker Nanoscope Analysis ASCII force export", probe_nanoscope_text, open_nanoscope_text},
      {"delimited", "generic delimited table, mapped with --columns", probe_delimited, open_delimited},
      {"ibw", "Asylum Research Igor binary wave v5 (.ibw), also per-point force-map export folders", probe_ibw, open_ibw},
      {"nanoscope", "Bruker/Veeco NanoScope force file (.spm, .000): single curves and force volumes", probe_nanoscope, open_nanoscope},
      {"park-tiff", "Park Systems TIFF with spectroscopy (tags 50438/50439)", probe_park_tiff, open_park_tiff},
      {"afm-workshop", "AFM Workshop force-distance CSV", probe_afm_workshop, open_afm_workshop},
      {"afm-workshop-map", "AFM Workshop mapping zip (one CSV per point)", probe_afm_workshop_map, open_afm_workshop_map},
      {"ntmdt-text", "NT-MDT Nova text export (3 columns, decimal commas)", probe_ntmdt_text, open_ntmdt_text},
      {"chiaro", "Optics11 Chiaro indentation text (or a zip of it)", probe_chiaro, open_chiaro},
      {"afmformats-tab", "afmformats .tab export", probe_afmformats_tab, open_afmformats_tab},
      {"afmformats-h5", "afmformats HDF5 export", probe_afmformats_h5, open_afmformats_h5},
      {"jpk", "JPK archive: .jpk-force, .jpk-force-map, .jpk-qi-data, .jpk-qi-series", probe_jpk, open_jpk},
  };
  return formats;
}

std::shared_ptr<FileData> load_file(const std::filesystem::path& path, std::uint64_t max_unpacked) {
  auto fd = std::make_shared<FileData>();
  fd->path = path;
  fd->max_unpacked = max_unpacked;
  fd->display = path.string();
  text::FileBytes fb = text::read_file(path, fd->display, max_unpacked);
  fd->bytes = std::move(fb.bytes);
  fd->gzip = fb.gzip;
  fd->is_directory = fb.is_directory;
  return fd;
}

VectorReader::VectorReader(std::string format, std::vector<ForceCurve> curves,
                           const ReadOptions& opts)
    : format_(std::move(format)), curves_(std::move(curves)) {
  for (auto& c : curves_) c.apply(opts.overrides);
}

std::optional<ForceCurve> VectorReader::next() {
  if (pos_ >= curves_.size()) return std::nullopt;
  return std::move(curves_[pos_++]);
}

}  // namespace afm::io::detail

namespace afm::io {

std::string describe_bytes(std::uint64_t bytes) { return text::describe_bytes(bytes); }

using detail::FileData;
using detail::registry;

namespace {

/// How a format's text that is not valid UTF-8 is read: Latin-1 for the formats written
/// by Java (JPK: java.util.Properties is ISO-8859-1, and its text export uses the platform
/// charset) or by Windows programs in the ANSI code page (NanoScope, Igor, Chiaro, Park);
/// the others (native, afmformats JSON, delimited, AFM Workshop, NT-MDT) are UTF-8 by
/// their spec or say nothing, so invalid bytes are replaced.
Utf8Fallback text_fallback(const std::string& format) {
  for (const char* f : {"jpk", "jpk-text", "nanoscope", "nanoscope-text", "ibw", "chiaro", "park-tiff"})
    if (format == f) return Utf8Fallback::latin1;
  return Utf8Fallback::replace;
}

/// Makes one string valid UTF-8, and records a warning naming `what` when it was not.
struct Utf8Fixer {
  Utf8Fallback fallback;
  std::vector<std::string> fixed;  ///< names of the fields that were not valid UTF-8
  std::string first_detail;

  void operator()(std::string& s, const std::string& what) {
    const std::size_t bad = first_invalid_utf8(s);
    if (bad == std::string_view::npos) return;
    if (first_detail.empty()) {
      first_detail = fmt::format("byte 0x{:02X} at offset {} of {}", static_cast<unsigned char>(s[bad]), bad,
                                 to_valid_utf8(what));
    }
    fixed.push_back(to_valid_utf8(what));
    s = to_valid_utf8(s, fallback);
  }
};

/// Every string of a curve made valid UTF-8 (metadata, extra keys and values, segment
/// labels and units, warnings), with one warning saying what was converted.
void make_text_valid(ForceCurve& c, Utf8Fallback fallback) {
  Utf8Fixer fix{fallback, {}, {}};
  Metadata& m = c.meta;
  for (auto [name, v] : {std::pair{"probe", &m.probe}, {"sample", &m.sample}, {"environment", &m.environment},
                         {"instrument", &m.instrument}, {"software", &m.software}, {"format", &m.format},
                         {"source_file", &m.source_file}, {"date", &m.date}, {"time", &m.time}}) {
    fix(*v, name);
  }
  bool bad_key = false;
  for (auto& [k, v] : m.extra) {
    fix(v, k);
    bad_key = bad_key || !is_valid_utf8(k);
  }
  if (bad_key) {
    std::map<std::string, std::string> extra;
    for (auto& [k, v] : m.extra) {
      std::string key = k;
      fix(key, "a metadata key");
      extra[key] = std::move(v);
    }
    m.extra = std::move(extra);
  }
  for (std::size_t i = 0; i < c.segments.size(); ++i) {
    fix(c.segments[i].label, fmt::format("segment {} label", i));
    fix(c.segments[i].lateral_unit, fmt::format("segment {} lateral unit", i));
  }
  for (auto& w : c.warnings) fix(w, "a reader warning");
  if (fix.fixed.empty()) return;
  std::string fields;
  for (std::size_t i = 0; i < fix.fixed.size() && i < 5; ++i) fields += (i ? ", " : "") + fix.fixed[i];
  if (fix.fixed.size() > 5) fields += fmt::format(" and {} more", fix.fixed.size() - 5);
  c.warnings.push_back(fmt::format("text not valid UTF-8 in {} ({}): {}", fields, fix.first_detail,
                                   fallback == Utf8Fallback::latin1 ? "read as Latin-1 (ISO-8859-1)"
                                                                    : "invalid bytes replaced by U+FFFD"));
}

/// Throws ParseError when a sample of the curve is not finite, or so large that a unit
/// conversion would make it infinite (kMaxSiMagnitude): an overflow in a unit conversion
/// (1e300 m in nm, a multiplier of 1e308) must never reach an analysis or a writer.
void require_finite(const ForceCurve& c, const std::string& file, std::size_t index) {
  for (std::size_t s = 0; s < c.segments.size(); ++s) {
    const Segment& seg = c.segments[s];
    for (auto [name, v] : {std::pair{"z", &seg.z_m}, {"deflection", &seg.deflection}, {"time", &seg.time_s},
                           {"measured height", &seg.height_measured_m}, {"lateral", &seg.lateral}}) {
      for (std::size_t k = 0; k < v->size(); ++k) {
        if (std::fabs((*v)[k]) <= detail::kMaxSiMagnitude) continue;
        FileLocation w;
        w.entry = fmt::format("curve {}, segment {} ({}), sample {}", index, s, seg.label, k);
        throw ParseError(file, w,
                         fmt::format("{} is {} after conversion to SI units: it overflows in a unit "
                                     "conversion or scaling; expected a finite value within +-{:.3g}",
                                     name, (*v)[k], detail::kMaxSiMagnitude));
      }
    }
  }
}

/// Wraps a format's reader: every curve leaves with valid UTF-8 text and finite samples.
class CheckedReader : public CurveReader {
 public:
  CheckedReader(std::unique_ptr<CurveReader> inner, std::string file)
      : inner_(std::move(inner)), file_(std::move(file)), fallback_(text_fallback(inner_->format())) {}

  std::optional<ForceCurve> next() override {
    own_failure_ = false;
    const std::size_t index = index_++;
    auto c = inner_->next();
    if (!c) return c;
    make_text_valid(*c, fallback_);
    own_failure_ = true;  // the inner reader is fine (see can_continue)
    require_finite(*c, file_, index);
    own_failure_ = false;
    return c;
  }
  std::optional<std::size_t> size_hint() const override { return inner_->size_hint(); }
  /// After this wrapper refused a curve the inner reader is intact: later curves can be read
  /// when there are any (size_hint), or when the inner reader says so.
  bool can_continue() const override {
    if (!own_failure_) return inner_->can_continue();
    const auto n = inner_->size_hint();
    return n ? index_ < *n : inner_->can_continue();
  }
  std::string format() const override { return inner_->format(); }

 private:
  std::unique_ptr<CurveReader> inner_;
  std::string file_;
  Utf8Fallback fallback_;
  std::size_t index_ = 0;
  bool own_failure_ = false;
};

const detail::Format& choose(const FileData& fd, const std::string& forced) {
  const auto& reg = registry();
  if (!forced.empty()) {
    for (const auto& f : reg) {
      if (f.name == forced) return f;
    }
    std::string names;
    for (const auto& f : reg) names += (names.empty() ? "" : ", ") + f.name;
    throw InvalidArgument("unknown format '" + forced + "' (known: " + names + ")");
  }
  if (!fd.is_directory && fd.bytes.empty()) {
    throw ParseError(fd.display, {}, "empty file");
  }
  const detail::Format* best = nullptr;
  int best_score = 0;
  for (const auto& f : reg) {
    const int s = f.probe(fd);
    if (s > best_score) {
      best_score = s;
      best = &f;
    }
  }
  if (best == nullptr) {
    if (fd.is_directory) {
      throw ParseError(fd.display, {}, "is a directory, not a curve file (give the files in it)");
    }
    throw UnsupportedFormat(fd.display +
                            ": format not recognised (no reader matched its content; "
                            "use --format to force one, or --columns for a generic table)");
  }
  return *best;
}

}  // namespace

std::unique_ptr<CurveReader> open(const std::filesystem::path& path, const ReadOptions& options) {
  auto fd = detail::load_file(path, options.max_unpacked_bytes);
  const auto& f = choose(*fd, options.format);
  if (!fd->is_directory && fd->bytes.empty()) throw ParseError(fd->display, {}, "empty file");
  return std::make_unique<CheckedReader>(f.open(fd, options), fd->display);
}

std::vector<ForceCurve> read_all(const std::filesystem::path& path, const ReadOptions& options) {
  auto reader = open(path, options);
  std::vector<ForceCurve> out;
  while (auto c = reader->next()) out.push_back(std::move(*c));
  return out;
}

std::string detect_format(const std::filesystem::path& path) {
  auto fd = detail::load_file(path);
  return choose(*fd, {}).name;
}

std::vector<FormatInfo> formats() {
  std::vector<FormatInfo> out;
  for (const auto& f : registry()) out.push_back({f.name, f.description});
  return out;
}

}  // namespace afm::io
