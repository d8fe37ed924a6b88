// JPK Instruments archives: .jpk-force, .jpk-force-map, .jpk-qi-data, .jpk-qi-series.
// The curve builder (one ForceCurve from an archive's curve, step by step) and the reader;
// the archive itself (folders, headers, channel decoding) is jpk_archive.cpp.
// Layout, conversion chain, sign conventions and quirks: docs/formats.md ("JPK").
#include "io/jpk.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <string_view>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "io/jpk_archive.hpp"

namespace afm::io::detail::jpk {

namespace {

bool finite(double x) { return std::isfinite(x); }

/// "2016-03-31 17\:51\:14.543 +0200" (already unescaped) -> ("2016-03-31", "17:51:14.543").
std::pair<std::string, std::string> split_timestamp(const std::string& ts) {
  auto parts = split_blank(ts);
  std::pair<std::string, std::string> out;
  if (!parts.empty()) out.first = parts[0];
  if (parts.size() > 1) out.second = parts[1];
  return out;
}

// Height channels, in order of preference. "height" is the piezo (z) signal; the
// measured heights come from the closed-loop sensor (strain gauge or capacitive), in
// afmformats' order of preference.
const char* const kPiezoChannels[] = {"height", "head-height"};
const char* const kMeasuredChannels[] = {"strainGaugeHeight", "capacitiveSensorHeight",
                                         "measuredHeight"};

/// The conversions of vDeflection from volts: to distance (the sensitivity), from distance
/// to force (the spring constant), or straight to force when there is no distance slot.
struct DeflectionMaps {
  std::optional<Linear> distance, force, direct_force;
};

/// A segment's piezo z and measured height, as read (JPK's sign: toward the sample is down).
struct Heights {
  std::vector<double> z, measured;
  std::string measured_name;
};

/// Builds one curve: the series header, the segments (kind, deflection, heights, lengths,
/// lateral, time), then the calibration, description, speed, grid and extra metadata.
class CurveBuilder {
 public:
  CurveBuilder(const ArchiveImpl& a, std::size_t ci_index)
      : a_(a), ci_(a.curves.at(ci_index)), mv_(&a.main, a.shared_ptr()) {}

  ForceCurve build() {
    c_.meta.format = "jpk";
    c_.meta.source_file = a_.file;
    c_.warnings = a_.archive_warnings;
    read_series_header();
    load_segments();
    choose_measured_channel();
    is_qi_ = sp_.starts_with("quantitative-imaging");
    for (std::size_t si = 0; si < segs_.size(); ++si) c_.segments.push_back(build_segment(si));
    if (inferred_kinds_) warn("segments have no style: kinds inferred from their order (extend, ..., retract)");
    set_calibration();
    set_description();
    set_speeds();
    set_grid();
    keep_extras();
    return std::move(c_);
  }

 private:
  const ArchiveImpl& a_;
  const CurveInfo& ci_;
  ForceCurve c_;
  JavaProperties index_props_;
  const JavaProperties* series_ = nullptr;
  PropertyView sv_, mv_;
  std::string sp_, mp_;  ///< key prefixes of the series and the main header ("<type>.")
  std::vector<std::unique_ptr<SegmentHeader>> segs_;
  std::string measured_all_;
  bool is_qi_ = false;
  double t0_ = 0.0;
  bool time_ok_ = true;
  bool inferred_kinds_ = false;
  std::optional<Linear> defl0_, force0_;  // calibration of the first segment
  std::set<std::string> used_z_, used_measured_;

  void warn(std::string w) { c_.warnings.push_back(std::move(w)); }

  /// A key of the series header, else of the main header.
  std::string stext(const std::string& key) const {
    std::string v = sv_.text(sp_ + key);
    return v.empty() ? mv_.text(mp_ + key) : v;
  }

  /// The series header: index/<i>/header.properties in maps, header.properties otherwise.
  void read_series_header() {
    series_ = &a_.main;
    if (ci_.indexed) {
      const std::string e = ci_.prefix + "header.properties";
      if (auto t = a_.zip->read_optional(e)) {
        index_props_ = a_.parse_entry(e, *t);
        series_ = &index_props_;
      } else {
        warn(e + " is missing: no position for this curve");
      }
    }
    sv_ = PropertyView(series_, a_.shared_ptr());
    const std::string& type = a_.type;
    sp_ = series_ == &a_.main ? type : sv_.text("type");
    if (sp_.empty() || series_ == &a_.main) {
      if (type == "force-scan-map") sp_ = ci_.indexed ? "force-scan-series" : type;
      else if (type == "quantitative-imaging-map") sp_ = ci_.indexed ? "quantitative-imaging-series" : type;
      else if (sp_.empty()) sp_ = type;
    }
    sp_ += ".";
    mp_ = type + ".";
  }

  void load_segments() {
    segs_.reserve(ci_.segments.size());
    for (auto s : ci_.segments) segs_.push_back(a_.load_segment(ci_, s));
    const std::size_t nseg = segs_.size();
    if (nseg == 0) {
      a_.fail(ci_.prefix + "segments/", "curve " + std::to_string(ci_.number) +
                                            " has no segments (expected " + ci_.prefix +
                                            "segments/<n>/ folders)");
    }
    if (auto n = sv_.integer(sp_ + "force-segments.count"); n && static_cast<std::size_t>(*n) != nseg) {
      warn(fmt::format("{} says force-segments.count={} but the archive has {} segment folder{}",
                       ci_.indexed ? ci_.prefix + "header.properties" : "header.properties", *n, nseg,
                       nseg == 1 ? "" : "s"));
    }
    for (std::size_t k = 0; k < nseg; ++k) {
      if (segs_[k]->number != k) {
        warn(fmt::format("segment folders are not numbered 0..{} (found {}); read in order", nseg - 1,
                         segs_[k]->number));
        break;
      }
    }
  }

  /// The measured-height channel: the first preferred one present in every segment (else
  /// per segment the first present, in read_heights).
  void choose_measured_channel() {
    for (const char* name : kMeasuredChannels) {
      bool all = true;
      for (const auto& sg : segs_) all = all && a_.present(*sg, name);
      if (all) {
        measured_all_ = name;
        return;
      }
    }
  }

  Segment build_segment(std::size_t si) {
    const SegmentHeader& sg = *segs_[si];
    Segment seg;
    const std::string style = segment_style(si);
    seg.label = style;
    seg.kind = parse_segment_kind(style);
    read_deflection(sg, si, seg);
    Heights h = read_heights(sg, si);
    const std::size_t n = fit_lengths(sg, si, style, seg, h);
    read_lateral(sg, n, seg);
    read_time(sg, si, n, seg);
    return seg;
  }

  /// Kind: the segment's style, else the series settings, else the name, else order.
  std::string segment_style(std::size_t si) {
    const SegmentHeader& sg = *segs_[si];
    const PropertyView& v = sg.view;
    const std::size_t nseg = segs_.size();
    std::string style = v.text("force-segment-header.settings.style");
    if (style.empty()) style = v.text("force-segment-header.settings.segment-settings.style");
    if (style.empty())
      style = stext("header.force-settings.segment." + std::to_string(sg.number) + ".style");
    if (style.empty() && is_qi_ && nseg == 2)
      style = sv_.text(sp_ + (si == 0 ? "header.quantitative-imaging-settings.extend.style"
                                      : "header.quantitative-imaging-settings.retract.style"));
    if (style.empty()) {
      std::string nm = v.text("force-segment-header.name.name");
      for (const char* s : {"extend", "retract", "pause", "modulation"}) {
        if (nm.starts_with(s)) style = s;
      }
    }
    if (style.empty()) {
      inferred_kinds_ = true;
      style = si == 0 ? "extend" : (si + 1 == nseg ? "retract" : "pause");
    }
    return style;
  }

  void note_unread(const Channel& ch) {
    if (ch.unread_bytes > 0)
      warn(fmt::format("{}: {} bytes beyond what the header promises (num-points) were not unpacked",
                       ch.entry, ch.unread_bytes));
    if (ch.trailing_bytes > 0)
      warn(fmt::format("{}: {} trailing byte{} after the last whole sample ignored", ch.entry,
                       ch.trailing_bytes, ch.trailing_bytes == 1 ? "" : "s"));
  }

  DeflectionMaps deflection_maps(const SegmentHeader& sg) const {
    DeflectionMaps m;
    if (auto d = a_.chain(sg, "vDeflection", "distance")) m.distance = compose(*d);
    if (auto f = a_.chain(sg, "vDeflection", "force")) {
      std::size_t split = 0;
      for (std::size_t k = 0; k < f->size(); ++k) {
        if ((*f)[k].slot == "distance") split = k + 1;
      }
      if (split > 0 && m.distance) m.force = compose(*f, split);
      else if (!m.distance) m.direct_force = compose(*f);
    }
    return m;
  }

  /// The distance and force conversions become metadata (sensitivity, k), applied later:
  /// every sample must stay within kMaxSiMagnitude through them (1e308 overflows).
  void check_conversions(const SegmentHeader& sg, const std::vector<double>& volts,
                         const DeflectionMaps& m) const {
    auto over = [](double y) { return !(std::fabs(y) <= kMaxSiMagnitude); };
    for (std::size_t i = 0; i < volts.size(); ++i) {
      const double x = volts[i];
      const double d = m.distance ? x * m.distance->a + m.distance->b : x;
      const char* bad = over(d) ? "distance" : nullptr;
      if (!bad && m.force && over(d * m.force->a + m.force->b)) bad = "force";
      if (!bad && m.direct_force && over(x * m.direct_force->a + m.direct_force->b)) bad = "force";
      if (bad) {
        const Linear& l = std::string_view(bad) == "distance" ? *m.distance
                                                              : (m.force ? *m.force : *m.direct_force);
        a_.fail(sg.header_entry, fmt::format("channel vDeflection: sample {} ({} V) overflows in the conversion to "
                                             "'{}' (multiplier {}, offset {}); expected a scaling that gives "
                                             "finite values",
                                             i, x, bad, l.a, l.b));
      }
    }
  }

  /// Deflection: vDeflection in volts; the distance (sensitivity) and force (spring
  /// constant) conversions become metadata.
  void read_deflection(const SegmentHeader& sg, std::size_t si, Segment& seg) {
    if (!a_.present(sg, "vDeflection")) {
      a_.fail(a_.listed(sg, "vDeflection") ? a_.data_entry(sg, "vDeflection") : sg.header_entry,
              "segment " + sg.dir + " has no vDeflection data (the deflection channel)");
    }
    Channel defl = a_.decode(sg, "vDeflection", a_.base_slot(sg, "vDeflection"));
    note_unread(defl);
    const DeflectionMaps m = deflection_maps(sg);
    check_conversions(sg, defl.values, m);
    if (si == 0 || !defl0_) {
      defl0_ = m.distance;
      force0_ = m.force;
    }
    seg.deflection = std::move(defl.values);
    if (m.direct_force && !m.distance) {
      // Force defined straight from volts: no sensitivity or k can be separated.
      seg.deflection_unit = DeflectionUnit::newton;
      for (double& x : seg.deflection) x = x * m.direct_force->a + m.direct_force->b;
      if (si == 0) warn("vDeflection converts to force without a distance slot: stored in N");
    } else {
      seg.deflection_unit = DeflectionUnit::volt;
      rescale_to_first(si, m, seg.deflection);
    }
  }

  /// Stored so that V * sensitivity * k is the file's own force: offsets, and a
  /// calibration differing from the first segment's, are folded into the volts.
  void rescale_to_first(std::size_t si, const DeflectionMaps& m, std::vector<double>& volts) {
    const auto& dmap = m.distance;
    const auto& fmap = m.force;
    const bool same = dmap && defl0_ && dmap->a == defl0_->a && dmap->b == 0.0 &&
                      ((!fmap && !force0_) || (fmap && force0_ && fmap->a == force0_->a && fmap->b == 0.0));
    if (!dmap || !defl0_ || same || defl0_->a == 0.0) return;
    const double ka = (fmap && force0_ && force0_->a != 0.0) ? force0_->a : 1.0;
    for (double& x : volts) {
      double d = x * dmap->a + dmap->b;
      if (fmap && force0_ && force0_->a != 0.0) d = d * fmap->a + fmap->b;
      x = d / (defl0_->a * ka);
    }
    if (dmap->a != defl0_->a || (fmap && force0_ && fmap->a != force0_->a))
      warn(fmt::format("segment {} has its own deflection calibration; rescaled to segment 0's", si));
  }

  /// z from the piezo height, measured height from the sensor.
  Heights read_heights(const SegmentHeader& sg, std::size_t si) {
    std::string zname;
    for (const char* name : kPiezoChannels) {
      if (a_.present(sg, name) && !a_.length_slot(sg, name, {"calibrated", "nominal"}).empty()) {
        zname = name;
        break;
      }
    }
    Heights h;
    h.measured_name = measured_all_;
    if (h.measured_name.empty()) {
      for (const char* name : kMeasuredChannels) {
        if (a_.present(sg, name)) {
          h.measured_name = name;
          break;
        }
      }
    }
    if (!h.measured_name.empty()) read_measured(sg, h);
    if (!zname.empty()) {
      const std::string slot = a_.length_slot(sg, zname, {"calibrated", "nominal"});
      Channel zc = a_.decode(sg, zname, slot);
      note_unread(zc);
      h.z = std::move(zc.values);
      used_z_.insert(zname + " (" + slot + ")");
    } else if (!h.measured.empty()) {
      h.z = h.measured;
      warn(fmt::format("segment {} has no piezo height channel: z is the measured height ({})", si,
                       h.measured_name));
    } else {
      a_.fail(sg.header_entry, "segment " + sg.dir +
                                   " has no height channel in metres (expected height, "
                                   "head-height or a measured height)");
    }
    return h;
  }

  void read_measured(const SegmentHeader& sg, Heights& h) {
    const std::string slot = a_.length_slot(sg, h.measured_name, {"nominal"});
    if (slot.empty()) return;
    try {
      Channel mc = a_.decode(sg, h.measured_name, slot);
      note_unread(mc);
      h.measured = std::move(mc.values);
      used_measured_.insert(h.measured_name + " (" + slot + ")");
    } catch (const ParseError& e) {
      warn(std::string("measured height not used: ") + e.what());
    }
  }

  /// Lengths: use what is there (the header may promise more); JPK heights decrease
  /// toward the sample, ours increase: z = -height. Returns the segment's length.
  std::size_t fit_lengths(const SegmentHeader& sg, std::size_t si, const std::string& style,
                          Segment& seg, Heights& h) {
    const std::size_t n_defl = seg.deflection.size();
    const std::size_t n = std::min(n_defl, h.z.size());
    if (!h.measured.empty() && h.measured.size() < n) {
      warn(fmt::format("segment {}: {} has {} samples, fewer than the {} of the others; dropped",
                       si, h.measured_name, h.measured.size(), n));
      h.measured.clear();
    }
    if (n_defl != h.z.size()) {
      warn(fmt::format("segment {}: vDeflection has {} samples and the height {}; using {}", si,
                       n_defl, h.z.size(), n));
    }
    const auto declared = sg.view.integer("force-segment-header.num-points");
    if (declared && static_cast<std::size_t>(*declared) != n) {
      warn(fmt::format("{} has {} samples, header says {} (using {})", a_.data_entry(sg, "vDeflection"),
                       n, *declared, n));
    }
    for (const auto& name : sg.channel_set) {
      if (!a_.present(sg, name)) {
        warn(fmt::format("segment {}: channel {} is listed but has no data", si, name));
      }
    }
    if (n < 4) {
      warn(fmt::format("segment {} ({}) has only {} point{}", si, style, n, n == 1 ? "" : "s"));
    }
    seg.deflection.resize(n);
    seg.z_m.resize(n);
    for (std::size_t k = 0; k < n; ++k) seg.z_m[k] = -h.z[k];
    if (!h.measured.empty()) {
      seg.height_measured_m.resize(n);
      for (std::size_t k = 0; k < n; ++k) seg.height_measured_m[k] = -h.measured[k];
    }
    return n;
  }

  void read_lateral(const SegmentHeader& sg, std::size_t n, Segment& seg) {
    if (!a_.present(sg, "hDeflection")) return;
    try {
      Channel h = a_.decode(sg, "hDeflection", {});
      if (h.values.size() >= n) {
        h.values.resize(n);
        seg.lateral = std::move(h.values);
        seg.lateral_unit = h.unit;
      }
    } catch (const ParseError& e) {
      warn(std::string("hDeflection not used: ") + e.what());
    }
  }

  /// Time: t = start + k * duration / num-points; each segment starts where the
  /// previous one's duration ends.
  void read_time(const SegmentHeader& sg, std::size_t si, std::size_t n, Segment& seg) {
    const PropertyView& v = sg.view;
    std::optional<double> dur = v.number("force-segment-header.duration");
    if (!dur) dur = v.number("force-segment-header.settings.segment-settings.duration");
    if (dur && (!finite(*dur) || *dur < 0.0)) {
      warn(fmt::format("segment {}: duration {} is not usable", si, *dur));
      dur.reset();
    }
    if (!dur) {
      if (time_ok_) warn(fmt::format("segment {} has no duration: no time from here on", si));
      time_ok_ = false;
      return;
    }
    seg.duration_s = *dur;
    if (!time_ok_) return;
    const auto declared = v.integer("force-segment-header.num-points");
    const std::size_t count = (declared && *declared > 0) ? static_cast<std::size_t>(*declared) : n;
    const double dt = count > 0 ? *dur / static_cast<double>(count) : 0.0;
    seg.time_s.resize(n);
    for (std::size_t k = 0; k < n; ++k) seg.time_s[k] = t0_ + static_cast<double>(k) * dt;
    t0_ += *dur;
  }

  /// Calibration (from the first segment).
  void set_calibration() {
    if (defl0_) {
      if (defl0_->a > 0.0) c_.meta.deflection_sensitivity_m_per_V = defl0_->a;
      else warn(fmt::format("vDeflection distance multiplier {} is not positive: no sensitivity", defl0_->a));
    }
    if (force0_) {
      if (force0_->a > 0.0) c_.meta.spring_constant_N_per_m = force0_->a;
      else warn(fmt::format("vDeflection force multiplier {} is not positive: no spring constant", force0_->a));
    }
  }

  void set_description() {
    c_.meta.instrument = stext("description.instrument");
    c_.meta.software = stext("description.source-software");
    if (const auto* ts = segs_.front()->view.find("force-segment-header.time-stamp")) {
      auto [d, t] = split_timestamp(*ts);
      c_.meta.date = d;
      c_.meta.time = t;
    } else if (const auto* st = a_.main.find(mp_ + "start-time")) {
      auto [d, t] = split_timestamp(*st);
      c_.meta.date = d;
      c_.meta.time = t;
    }
  }

  /// Piezo speed of segment si from its settings (z-start, z-end, duration).
  std::optional<double> speed(std::size_t si) const {
    const PropertyView& v = segs_[si]->view;
    auto zs = v.number("force-segment-header.settings.segment-settings.z-start");
    auto ze = v.number("force-segment-header.settings.segment-settings.z-end");
    auto du = v.number("force-segment-header.settings.segment-settings.duration");
    if (is_qi_ && (!zs || !ze || !du)) {
      const std::string q = sp_ + "header.quantitative-imaging-settings." +
                            (c_.segments[si].kind == SegmentKind::retract ? "retract." : "extend.");
      zs = sv_.number(q + "z-start");
      ze = sv_.number(q + "z-end");
      du = sv_.number(q + "duration");
    }
    if (!zs || !ze || !du || !finite(*zs) || !finite(*ze) || !finite(*du) || *du <= 0.0)
      return std::nullopt;
    const double s = std::abs(*zs - *ze) / *du;
    if (!(s > 0.0)) return std::nullopt;
    return s;
  }

  void set_speeds() {
    auto& meta = c_.meta;
    if (auto a = c_.index_of(SegmentKind::approach)) meta.velocity_m_per_s = speed(*a);
    if (auto r = c_.index_of(SegmentKind::retract)) {
      auto s = speed(*r);
      if (s && (!meta.velocity_m_per_s || std::abs(*s - *meta.velocity_m_per_s) > 1e-9 * *s))
        meta.retract_velocity_m_per_s = s;
      if (!meta.velocity_m_per_s) meta.velocity_m_per_s = s;
    }
  }

  /// Position in the map.
  void set_grid() {
    GridPosition g;
    g.index = ci_.number;
    g.x_m = sv_.number(sp_ + "header.position.x");
    g.y_m = sv_.number(sp_ + "header.position.y");
    if (g.x_m && !finite(*g.x_m)) g.x_m.reset();
    if (g.y_m && !finite(*g.y_m)) g.y_m.reset();
    const auto nx = mv_.integer(mp_ + "position-pattern.grid.ilength");
    const auto ny = mv_.integer(mp_ + "position-pattern.grid.jlength");
    if (ci_.indexed && nx && ny && *nx > 0 && *ny > 0) {
      g.nx = static_cast<std::size_t>(*nx);
      g.ny = static_cast<std::size_t>(*ny);
      set_grid_index(g);
    }
    if (ci_.indexed || g.x_m || g.y_m) c_.meta.grid = g;
  }

  void set_grid_index(GridPosition& g) {
    const bool back_and_forth = mv_.text(mp_ + "position-pattern.back-and-forth") == "true";
    const auto pi = sv_.integer(sp_ + "header.position-index");
    if (!pi) return;
    const auto p = static_cast<unsigned long long>(*pi);
    const auto w = static_cast<unsigned long long>(*g.nx);
    const auto h = static_cast<unsigned long long>(*g.ny);
    if (p / w < h) {
      std::size_t iy = static_cast<std::size_t>(p / w);
      std::size_t ix = static_cast<std::size_t>(p % w);
      // Back-and-forth scans run the odd rows right to left.
      if (back_and_forth && iy % 2 == 1) ix = static_cast<std::size_t>(w - 1 - ix);
      g.ix = ix;
      g.iy = iy;
    } else {
      warn(fmt::format("position-index {} is outside the {}x{} grid", p, w, h));
    }
  }

  /// Other values worth keeping.
  void keep_extras() {
    auto keep = [this](const std::string& k, const std::string& val) {
      if (!val.empty()) c_.meta.extra[k] = val;
    };
    const JavaProperties& main = a_.main;
    keep("jpk_type", a_.type);
    keep("jpk_file_format_version", main.find("file-format-version") ? *main.find("file-format-version") : "");
    keep("user", stext("description.user-name"));
    keep("jpk_approach_id", segs_.front()->view.text("force-segment-header.approach-id"));
    std::string setpoint = stext("header.force-settings.relative-setpoint");
    if (setpoint.empty()) setpoint = stext("header.quantitative-imaging-settings.relative-setpoint");
    if (setpoint.empty()) setpoint = stext("settings.force-settings.relative-setpoint");
    keep("jpk_relative_setpoint_V", setpoint);
    std::string zstart = stext("header.force-settings.relative-z-start");
    if (zstart.empty()) zstart = stext("settings.force-settings.relative-z-start");
    keep("jpk_relative_z_start_m", zstart);
    std::string zs, ms;
    for (const auto& s : used_z_) zs += (zs.empty() ? "" : ", ") + s;
    for (const auto& s : used_measured_) ms += (ms.empty() ? "" : ", ") + s;
    keep("jpk_z_channel", zs.empty() ? std::string() : "-" + zs);
    keep("jpk_height_measured_channel", ms.empty() ? std::string() : "-" + ms);
  }
};

}  // namespace

ForceCurve build_curve(const ArchiveImpl& archive, std::size_t ci_index) {
  return CurveBuilder(archive, ci_index).build();
}

}  // namespace afm::io::detail::jpk

namespace afm::io::detail {

namespace {

class JpkReader : public CurveReader {
 public:
  JpkReader(std::shared_ptr<const FileData> data, const ReadOptions& opts)
      : archive_(std::move(data)), overrides_(opts.overrides) {}

  std::optional<ForceCurve> next() override {
    if (pos_ >= archive_.curve_count()) return std::nullopt;
    const std::size_t i = pos_++;
    can_continue_ = pos_ < archive_.curve_count();  // a corrupt curve leaves the others readable
    ForceCurve c = archive_.curve(i);
    can_continue_ = false;  // an override error is the same for every curve
    c.apply(overrides_);
    can_continue_ = true;
    return c;
  }
  std::optional<std::size_t> size_hint() const override { return archive_.curve_count(); }
  bool can_continue() const override { return can_continue_; }
  std::string format() const override { return "jpk"; }

 private:
  jpk::Archive archive_;
  CalibrationOverrides overrides_;
  std::size_t pos_ = 0;
  bool can_continue_ = true;
};

bool contains_bytes(std::string_view hay, std::string_view needle) {
  return hay.find(needle) != std::string_view::npos;
}

}  // namespace

int probe_jpk(const FileData& fd) {
  if (fd.is_directory || !ZipArchive::looks_like_zip(fd.view())) return 0;
  try {
    ZipArchive zip(fd.view(), fd.display, fd.max_unpacked);
    auto head = zip.read_optional("header.properties");
    if (!head) return 0;
    const auto props = JavaProperties::parse(*head, fd.display, "header.properties");
    const std::string* type = props.find("type");
    static const char* const kTypes[] = {"force-scan-series", "force-scan-map",
                                         "quantitative-imaging-map", "quantitative-imaging-series"};
    if (type != nullptr) {
      for (const char* t : kTypes) {
        if (*type == t) return 100;
      }
    }
    if (props.find("jpk-data-file") != nullptr) return 90;
    for (const auto& n : zip.names()) {
      if (n.find("segment-header.properties") != std::string::npos) return 60;
    }
    return 0;
  } catch (const Error&) {
    // An unreadable zip (truncated, corrupt) that names JPK entries: claim it weakly so
    // that opening it reports what is wrong with it.
    const std::string_view b = fd.view();
    if (contains_bytes(b, "segment-header.properties") ||
        contains_bytes(b, "shared-data/header.properties")) {
      return 20;
    }
    return 0;
  }
}

std::unique_ptr<CurveReader> open_jpk(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  return std::make_unique<JpkReader>(std::move(fd), opts);
}

}  // namespace afm::io::detail
