#include "afm/figures.hpp"

#include <filesystem>

#include <fmt/format.h>

namespace afm::figures {

namespace {
const char* segment_color(SegmentKind k) {
  switch (k) {
    case SegmentKind::approach: return "#0072B2";
    case SegmentKind::retract: return "#D55E00";
    case SegmentKind::dwell: return "#009E73";
    case SegmentKind::modulation: return "#CC79A7";
    case SegmentKind::unknown: break;
  }
  return "#555555";
}
}  // namespace

plot::Figure curve(const ForceCurve& c, const CurveFigureOptions& o) {
  plot::Figure f;
  f.title = !o.title.empty() ? o.title
            : !c.meta.source_file.empty() ? std::filesystem::path(c.meta.source_file).filename().string()
                                          : "force curve";
  f.x_label = "piezo position z (nm), toward the sample";
  f.y_label = o.force ? "force F (nN)" : "cantilever deflection d (nm)";
  for (std::size_t i = 0; i < c.segments.size(); ++i) {
    const Segment& s = c.segments[i];
    plot::Series ser;
    ser.label = c.segments.size() > 2 ? fmt::format("{} {}", to_string(s.kind), i) : to_string(s.kind);
    ser.color = segment_color(s.kind);
    const auto y = o.force ? c.force_N(i) : c.deflection_m(i);
    ser.x.reserve(s.size());
    ser.y.reserve(s.size());
    for (std::size_t j = 0; j < s.size(); ++j) {
      ser.x.push_back(s.z_m[j] * 1e9);
      ser.y.push_back(y[j] * 1e9);
    }
    f.series.push_back(std::move(ser));
  }
  f.key = "top left";
  return f;
}

}  // namespace afm::figures
