// Internal: JPK Instruments archives (.jpk-force, .jpk-force-map, .jpk-qi-data,
// .jpk-qi-series). A zip of Java-properties headers and raw big-endian .dat channels:
//   header.properties                          type=force-scan-series | force-scan-map |
//                                              quantitative-imaging-map | -series
//   shared-data/header.properties              lcd-info.N.* (encoders, conversions) and
//                                              force-segment-header-info.N.* (file format 2.0)
//   [index/<i>/header.properties]              maps: position x/y, position-index
//   [index/<i>/]segments/<s>/segment-header.properties
//   [index/<i>/]segments/<s>/channels/<name>.dat
// The public reader (format "jpk") builds ForceCurves from this; Archive also hands out
// any channel in any of JPK's own calibration slots, which is how the tests compare with
// values stated in JPK's terms (e.g. "height, nominal slot").
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <cstdint>

#include "afm/curve.hpp"
#include "io/format.hpp"

namespace afm::io::detail::jpk {

/// One channel of one segment in one calibration slot.
struct Channel {
  std::string name;
  std::string slot;   ///< the slot the values are in ("volts", "nominal", "force", "raw", ...)
  std::string unit;   ///< that slot's unit as the file states it ("V", "m", "N"; "" for raw)
  std::vector<double> values;
  std::size_t declared_points = 0;  ///< the header's num-points (0 when it gives none)
  std::size_t trailing_bytes = 0;   ///< bytes after the last whole sample (ignored)
  std::uint64_t unread_bytes = 0;   ///< bytes beyond what the header promises (never unpacked)
  std::string entry;                ///< the .dat entry the values came from
};

struct ArchiveImpl;

class Archive {
 public:
  /// Opens the archive. Throws ParseError naming the file (not a zip, no
  /// header.properties, no segments) or UnsupportedFormat (not a JPK archive).
  explicit Archive(std::shared_ptr<const FileData> data);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  /// The top-level `type=`: force-scan-series, force-scan-map, quantitative-imaging-map
  /// or quantitative-imaging-series.
  const std::string& type() const;
  bool is_map() const;
  /// Curves in the archive (1 for single curves), in ascending index order.
  std::size_t curve_count() const;
  /// The file's own number of curve i (the <i> of index/<i>/; 0 for a single curve).
  std::size_t curve_number(std::size_t i) const;
  /// Segment folders of curve i (their count; folder numbers may have gaps).
  std::size_t segment_count(std::size_t curve) const;
  /// Channel names the segment header lists (channels.list).
  std::vector<std::string> channel_names(std::size_t curve, std::size_t segment) const;

  /// Channel `name` of a segment (segment = position in the curve's segment list) in
  /// calibration slot `slot`: "" = the channel's default slot, "raw" = the stored
  /// integers, else a slot of its conversion set. The encoder and each conversion
  /// (followed through base-calibration-slot) are applied in turn. Throws ParseError
  /// when the channel or slot is absent or undefined, or the data are corrupt.
  Channel channel(std::size_t curve, std::size_t segment, const std::string& name,
                  const std::string& slot = {}) const;

  /// Curve i in libafm's model (docs/formats.md, "JPK"). Throws ParseError naming the
  /// entry when this curve is corrupt; other curves stay readable.
  ForceCurve curve(std::size_t i) const;

 private:
  std::unique_ptr<ArchiveImpl> impl_;  ///< jpk_archive.hpp
};

}  // namespace afm::io::detail::jpk
