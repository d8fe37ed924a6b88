// Internal: the JPK archive's contents (jpk_archive.cpp) as the curve builder (jpk.cpp)
// sees them: curve and segment folders, segment headers, channel decoding through JPK's
// conversion chains. Layout and conventions: docs/formats.md ("JPK").
#pragma once

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "io/jpk.hpp"
#include "io/jpk_properties.hpp"
#include "io/zip.hpp"

namespace afm::io::detail::jpk {

inline constexpr std::string_view kReader = "JPK reader: ";

/// One linear conversion y = x * multiplier + offset into `slot`.
struct Step {
  std::string slot;
  double multiplier = 1.0;
  double offset = 0.0;
  std::string unit;
};

/// y = x * a + b for a run of steps.
struct Linear {
  double a = 1.0, b = 0.0;
};

/// Blank-separated words (spaces and tabs) of `s`.
std::vector<std::string> split_blank(std::string_view s);

/// The steps [from, to) composed into one linear map.
Linear compose(const std::vector<Step>& steps, std::size_t from = 0,
               std::size_t to = static_cast<std::size_t>(-1));

struct CurveInfo {
  std::size_t number = 0;       ///< <i> of index/<i>/, 0 for a single curve
  std::string prefix;           ///< "index/<i>/" or ""
  bool indexed = false;
  std::vector<std::size_t> segments;  ///< segment folder numbers, ascending
};

struct SegmentHeader {
  std::size_t number = 0;
  std::string dir;           ///< "segments/<s>/" with the curve prefix
  std::string header_entry;  ///< dir + "segment-header.properties"
  JavaProperties props;
  PropertyView view;
  std::vector<std::string> channels;  ///< channels.list
  std::set<std::string> channel_set;
};

struct ArchiveImpl {
  std::shared_ptr<const FileData> data;
  std::string file;
  std::unique_ptr<ZipArchive> zip;
  JavaProperties main;
  std::optional<JavaProperties> shared;
  std::string type;
  std::vector<CurveInfo> curves;
  std::vector<std::string> archive_warnings;

  const JavaProperties* shared_ptr() const { return shared ? &*shared : nullptr; }

  /// ParseError naming the file and (when not empty) the entry.
  [[noreturn]] void fail(const std::string& entry, const std::string& msg) const;
  JavaProperties parse_entry(const std::string& entry, const std::string& text) const;
  /// Segment folder `number` of curve `ci`: its header and channel list.
  std::unique_ptr<SegmentHeader> load_segment(const CurveInfo& ci, std::size_t number) const;
  bool listed(const SegmentHeader& sg, std::string_view name) const;
  std::string data_entry(const SegmentHeader& sg, const std::string& name) const;
  /// Listed in the header and its data present (raster channels need no entry).
  bool present(const SegmentHeader& sg, const std::string& name) const;
  std::string base_slot(const SegmentHeader& sg, const std::string& name) const;
  /// The conversions from the base slot to `target`, in the order they apply; nullopt
  /// when `target` or a slot on the way is not defined. Follows base-calibration-slot.
  std::optional<std::vector<Step>> chain(const SegmentHeader& sg, const std::string& name,
                                         const std::string& target) const;
  /// Decodes a channel into `slot` ("" = default, "raw" = stored numbers).
  Channel decode(const SegmentHeader& sg, const std::string& name, const std::string& slot) const;
  /// A converted sample beyond kMaxSiMagnitude: the file's scaling overflows (a multiplier
  /// of 1e308), an input error naming the channel, the sample and the conversion.
  [[noreturn]] void overflow(const SegmentHeader& sg, const Channel& ch, std::size_t i, double raw,
                             const std::string& conversion, double multiplier, double offset) const;
  /// The first of `prefs` (then the default and the base slot) that is defined and in
  /// metres; "" when none.
  std::string length_slot(const SegmentHeader& sg, const std::string& name,
                          std::initializer_list<const char*> prefs) const;
};

/// Curve `ci_index` of the archive in libafm's model (jpk.cpp).
ForceCurve build_curve(const ArchiveImpl& archive, std::size_t ci_index);

}  // namespace afm::io::detail::jpk
