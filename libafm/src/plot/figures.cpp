#include "afm/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "afm/baseline.hpp"
#include "afm/error.hpp"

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

// A gap in a drawn line after sample i (gnuplot does not join across an undefined point).
// Called last per series, from the highest index down, so that earlier indices stay valid.
void break_line(plot::Series& s, std::size_t i) {
  if (i + 1 >= s.x.size()) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.x.insert(s.x.begin() + static_cast<std::ptrdiff_t>(i + 1), nan);
  s.y.insert(s.y.begin() + static_cast<std::ptrdiff_t>(i + 1), nan);
}

// One key entry per segment kind (a map curve's six modulation segments share one colour
// and one entry, so that the key does not cover the curve).
std::string segment_label(const ForceCurve& c, std::size_t i) {
  for (std::size_t j = 0; j < i; ++j)
    if (c.segments[j].kind == c.segments[i].kind) return {};
  return to_string(c.segments[i].kind);
}

std::string curve_title(const ForceCurve& c, const CurveFigureOptions& o) {
  return !o.title.empty() ? o.title
         : !c.meta.source_file.empty() ? std::filesystem::path(c.meta.source_file).filename().string()
                                       : "force curve";
}
}  // namespace

plot::Figure curve(const ForceCurve& c, const CurveFigureOptions& o) {
  plot::Figure f;
  f.title = curve_title(c, o);
  f.y_label = o.force ? "force F (nN)" : "cantilever deflection d (nm)";
  // Keys go where the curve is flat: vs z the contact line rises on the right, so top left;
  // vs separation the contact is at s <= 0 on the left, so top right.
  f.key = o.separation ? "top right" : "top left";
  f.pad = 0.05;  // markers at the extremes (the pull-off minimum) stay inside the axes
  if (!o.annotate && !o.separation) {
    f.x_label = "piezo position z (nm), toward the sample";
    for (std::size_t i = 0; i < c.segments.size(); ++i) {
      const Segment& s = c.segments[i];
      plot::Series ser;
      ser.label = segment_label(c, i);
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
    return f;
  }

  // Annotated / separation: the pull-off analysis gives the baselines, the contact point
  // and the snap-in / snap-off; y is k d (force) or d, in nano units.
  const adhesion::PulloffResult r = adhesion::analyze_pulloff(c, o.pulloff);
  const double k = o.force ? c.spring_constant() : 1.0;
  const auto ia = c.index_of(SegmentKind::approach);
  const auto ir = c.index_of(SegmentKind::retract);
  if (o.separation && !r.contact.found)
    throw InvalidArgument("curve figure vs separation: no contact point found on the approach (" +
                          (adhesion::flag_names(r.flags).empty() ? std::string("no approach")
                                                                 : adhesion::flag_names(r.flags).front()) +
                          "); plot it vs z instead");
  f.x_label = o.separation ? "tip-sample separation s = (z_c - z) + d (nm)"
                           : "piezo position z (nm), toward the sample";
  if (o.separation)
    f.y_label = o.force ? "force F (nN), baseline subtracted" : "cantilever deflection d (nm), baseline subtracted";
  // The baseline of a segment: the approach's for approach (and others), the retract's for
  // the retract (methods.md section 1: each segment its own baseline).
  auto baseline_of = [&](std::size_t i) -> const baseline::LineFit* {
    if (ir && i == *ir && r.retract_baseline.valid) return &r.retract_baseline;
    if (r.approach_baseline.valid) return &r.approach_baseline;
    return nullptr;
  };
  struct Xy {
    std::vector<double> x, y;  // SI: m, deflection m (baseline subtracted in separation mode)
  };
  auto segment_xy = [&](std::size_t i) {
    const Segment& s = c.segments[i];
    Xy out;
    std::vector<double> d = c.deflection_m(i);
    const std::size_t n = std::min(s.z_m.size(), d.size());
    d.resize(n);
    if (o.separation) {
      const baseline::LineFit* b = baseline_of(i);
      if (b) baseline::subtract(*b, std::span<const double>(s.z_m.data(), n), d);
      out.x = adhesion::tip_sample_separation(std::span<const double>(s.z_m.data(), n), d, r.contact.z_m);
    } else {
      out.x.assign(s.z_m.begin(), s.z_m.begin() + static_cast<std::ptrdiff_t>(n));
    }
    out.y = std::move(d);
    return out;
  };
  std::vector<Xy> xy(c.segments.size());
  for (std::size_t i = 0; i < c.segments.size(); ++i) {
    xy[i] = segment_xy(i);
    plot::Series ser;
    const Segment& s = c.segments[i];
    ser.label = segment_label(c, i);
    ser.color = segment_color(s.kind);
    for (std::size_t j = 0; j < xy[i].x.size(); ++j) {
      ser.x.push_back(xy[i].x[j] * 1e9);
      ser.y.push_back(k * xy[i].y[j] * 1e9);
    }
    f.series.push_back(std::move(ser));
  }
  if (!o.annotate) return f;

  // Baselines: the fitted lines over their segment (vs z), or y = 0 (vs separation).
  auto add_baseline = [&](std::size_t i, const baseline::LineFit& b, const char* label, const char* color) {
    plot::Series ser;
    ser.label = label;
    ser.color = color;
    ser.dashed = true;
    ser.width = 1.2;
    const auto [lo, hi] = std::minmax_element(xy[i].x.begin(), xy[i].x.end());
    if (lo == xy[i].x.end()) return;
    for (double x : {*lo, *hi}) {
      ser.x.push_back(x * 1e9);
      ser.y.push_back(o.separation ? 0.0 : k * b.at(x) * 1e9);
    }
    f.series.push_back(std::move(ser));
  };
  if (ia && r.approach_baseline.valid) {
    add_baseline(*ia, r.approach_baseline, "approach baseline (fit)", "#004466");
    const auto& b = r.approach_baseline;
    double from = b.z_lo_m, to = b.z_hi_m;
    if (o.separation) {
      from = r.contact.z_m - b.z_hi_m;
      to = r.contact.z_m - b.z_lo_m;
    }
    f.bands.push_back({from * 1e9, to * 1e9, "approach baseline window", "#9ecae1", true});
  }
  if (ir && r.retract_baseline.valid) {
    add_baseline(*ir, r.retract_baseline, "retract baseline (fit)", "#7a2e00");
    // The retract's own window (it differs from the approach's, docs/adhesion.md); vs z
    // only (the retract's separation origin is its own leave-contact point).
    if (!o.separation)
      f.bands.push_back({r.retract_baseline.z_lo_m * 1e9, r.retract_baseline.z_hi_m * 1e9,
                         "retract baseline window", "#fdd0a2", true});
  }
  if (ia && r.contact.found) {
    const double zc = r.contact.z_m;
    const double x = o.separation ? 0.0 : zc;
    const double y = o.separation ? 0.0 : k * r.approach_baseline.at(zc);
    f.markers.push_back({x * 1e9, y * 1e9, "contact point", "#000000", plot::Shape::circle});
  }
  if (ia && r.snap_in_deflection_m && r.contact.found) {
    // The approach minimum before the contact index, as the analysis locates the snap-in.
    const Segment& s = c.segments[*ia];
    const auto& b = r.approach_baseline;
    const std::vector<double> d = c.deflection_m(*ia);
    const std::size_t n = std::min(s.z_m.size(), d.size());
    const bool inc = n > 1 && s.z_m.front() <= s.z_m.back();
    std::size_t imin = n;
    double dmin = 0.0;
    for (std::size_t kk = 0; kk < n; ++kk) {
      const std::size_t i = inc ? kk : n - 1 - kk;
      if (i == r.contact.index) break;
      const double v = d[i] - b.at(s.z_m[i]);
      if (v < dmin) {
        dmin = v;
        imin = i;
      }
    }
    if (imin < n) {
      f.markers.push_back({xy[*ia].x[imin] * 1e9, k * xy[*ia].y[imin] * 1e9, "snap-in", "#009E73", plot::Shape::triangle});
      if (o.separation && imin > 0) break_line(f.series[*ia], imin - 1);
    }
  }
  if (ir && r.snap_off_index && *r.snap_off_index < xy[*ir].x.size()) {
    const std::size_t i = *r.snap_off_index;
    const std::string label =
        r.pulloff_force_N ? fmt::format("pull-off {:.2f} nN", *r.pulloff_force_N * 1e9)
        : r.pulloff_deflection_m ? fmt::format("pull-off {:.2f} nm", *r.pulloff_deflection_m * 1e9)
                                 : std::string("snap-off");
    f.markers.push_back({xy[*ir].x[i] * 1e9, k * xy[*ir].y[i] * 1e9, label, "#D55E00", plot::Shape::diamond});
    // Vs separation the snap-off moves the tip by the jump in deflection: the two samples
    // around it are not joined (a line would be a diagonal no tip travelled along).
    if (o.separation) break_line(f.series[*ir], i);
  }
  return f;
}

}  // namespace afm::figures
