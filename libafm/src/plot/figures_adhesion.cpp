// Adhesion figures: pull-off distributions per group (thesis Fig. 3.9), the Hamaker table
// as a bar chart against literature values (thesis Tables 3.6/3.7) and force maps.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/units.hpp"

namespace afm::figures {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Okabe & Ito (2008) colours, as plot::render's palette; light tints for the bands.
constexpr const char* kPopColor[] = {"#D55E00", "#0072B2", "#009E73", "#CC79A7"};
constexpr const char* kPopTint[] = {"#f4c9a8", "#a9cfe8", "#a6dccb", "#ecc9dc"};

double normal_pdf(double x, double mu, double sd) {
  const double u = (x - mu) / sd;
  return std::exp(-0.5 * u * u) / (sd * std::sqrt(2.0 * M_PI));
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Pull-off distribution

PulloffDistribution pulloff_distribution(const PulloffGroupData& g, const PulloffFigureOptions& o) {
  if (g.deflection_m.empty())
    throw InvalidArgument("pull-off distribution '" + g.key + "': no curve passed the analysis (" +
                          std::to_string(g.rejected) + " rejected)");
  PulloffDistribution d;
  d.key = g.key;
  d.rejected = g.rejected;
  d.force = o.prefer_force && !g.force_N.empty() && g.force_N.size() == g.deflection_m.size();
  d.values = d.force ? g.force_N : g.deflection_m;
  d.summary = stats::summarize(d.values, o.coverage);
  d.mixture = stats::detect_populations(d.values, o.mixture, o.coverage);
  const std::size_t n = d.values.size();
  std::size_t bins = o.bins;
  if (bins == 0) {
    // Sturges (1926) or the square-root rule, whichever gives more bins.
    const double sturges = std::ceil(std::log2(static_cast<double>(n)) + 1.0);
    const double root = std::ceil(std::sqrt(static_cast<double>(n)));
    bins = static_cast<std::size_t>(std::clamp(std::max(sturges, root), 1.0, 60.0));
  }
  const auto [lo_it, hi_it] = std::minmax_element(d.values.begin(), d.values.end());
  double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) {
    const double half = lo != 0.0 ? 0.05 * std::abs(lo) : 1e-12;
    lo -= half;
    hi += half;
    bins = 1;
  }
  const double w = (hi - lo) / static_cast<double>(bins);
  d.bin_edges.resize(bins + 1);
  for (std::size_t b = 0; b <= bins; ++b) d.bin_edges[b] = lo + w * static_cast<double>(b);
  d.bin_edges.back() = hi;
  d.counts.assign(bins, 0);
  for (double v : d.values) {
    auto b = static_cast<std::size_t>(std::floor((v - lo) / w));
    if (b >= bins) b = bins - 1;  // the maximum belongs to the last bin
    ++d.counts[b];
  }
  return d;
}

plot::Figure pulloff_figure(const PulloffDistribution& d, const PulloffFigureOptions& o) {
  const double unit = 1e-9;  // nN or nm
  const char* u = d.force ? "nN" : "nm";
  plot::Figure f;
  f.title = !o.title.empty() ? o.title : "pull-off distribution: " + d.key;
  f.x_label = d.force ? "pull-off force F (nN)" : "pull-off deflection delta (nm)";
  f.y_label = "curves per bin (count)";
  // Every number is in the key below the plot (no label floats over the bars, where the
  // means of close populations would overlap); the group is in the title.
  f.key = "below";
  const std::size_t bins = d.counts.size();
  const double w = (d.bin_edges.back() - d.bin_edges.front()) / static_cast<double>(bins);
  plot::Series h;
  h.label = fmt::format("n = {}{}", d.values.size(), d.rejected > 0 ? fmt::format(" ({} rejected)", d.rejected) : "");
  h.style = plot::Style::boxes;
  h.color = "#999999";
  double ymax = 0.0;
  for (std::size_t b = 0; b < bins; ++b) {
    h.x.push_back(0.5 * (d.bin_edges[b] + d.bin_edges[b + 1]) / unit);
    h.y.push_back(static_cast<double>(d.counts[b]));
    ymax = std::max(ymax, h.y.back());
  }
  f.series.push_back(std::move(h));

  // The fitted populations, scaled to counts per bin, each with its mean +- 95 % in the key.
  const double n = static_cast<double>(d.values.size());
  double xlo = d.bin_edges.front(), xhi = d.bin_edges.back();
  for (const auto& p : d.mixture.populations) {
    if (p.fit_sd > 0.0) {
      xlo = std::min(xlo, p.fit_mean - 3.5 * p.fit_sd);
      xhi = std::max(xhi, p.fit_mean + 3.5 * p.fit_sd);
    }
  }
  const bool several = d.mixture.populations.size() > 1;
  // Two decimals, more when the 95 % half-width is below 0.1 (two significant digits of it).
  auto mean_text = [&](const stats::Summary& s) {
    const double ci = s.ci95 / unit;
    const int digits = ci > 0 && ci < 0.1 ? static_cast<int>(1 - std::floor(std::log10(ci))) : 2;
    return fmt::format("mean {:.{}f} ± {:.{}f} {}", s.mean / unit, digits, ci, digits, u);
  };
  constexpr std::size_t kSamples = 200;
  for (std::size_t pi = 0; pi < d.mixture.populations.size(); ++pi) {
    const auto& p = d.mixture.populations[pi];
    if (!(p.fit_sd > 0.0)) continue;
    plot::Series s;
    s.label = several ? fmt::format("{} ({:.2f}): {}", p.label, p.weight, mean_text(p.summary))
                      : "fit, " + mean_text(d.summary);
    s.color = kPopColor[pi % 4];
    s.width = 2.0;
    for (std::size_t j = 0; j <= kSamples; ++j) {
      const double x = xlo + (xhi - xlo) * static_cast<double>(j) / kSamples;
      s.x.push_back(x / unit);
      s.y.push_back(p.weight * n * w * normal_pdf(x, p.fit_mean, p.fit_sd));
      ymax = std::max(ymax, s.y.back());
    }
    f.series.push_back(std::move(s));
  }
  if (several) {
    plot::Series s;
    s.label = "mixture";
    s.color = "#000000";
    s.dashed = true;
    s.width = 1.2;
    for (std::size_t j = 0; j <= kSamples; ++j) {
      const double x = xlo + (xhi - xlo) * static_cast<double>(j) / kSamples;
      double y = 0.0;
      for (const auto& p : d.mixture.populations)
        if (p.fit_sd > 0.0) y += p.weight * n * w * normal_pdf(x, p.fit_mean, p.fit_sd);
      s.x.push_back(x / unit);
      s.y.push_back(y);
    }
    f.series.push_back(std::move(s));
  }
  // Mean (line) and 95 % interval (band) of each population (one population: the group),
  // unlabelled: the key gives the numbers in the population's colour.
  auto mean_band = [&](const stats::Summary& s, std::size_t ci) {
    f.lines.push_back({s.mean / unit, true, "", kPopColor[ci % 4], false});
    if (s.n > 1) f.bands.push_back({(s.mean - s.ci95) / unit, (s.mean + s.ci95) / unit, "", kPopTint[ci % 4], true});
  };
  if (several) {
    for (std::size_t pi = 0; pi < d.mixture.populations.size(); ++pi) mean_band(d.mixture.populations[pi].summary, pi);
  } else {
    mean_band(d.summary, 0);
  }
  if (d.mixture.populations.empty() || !(d.mixture.populations.front().fit_sd > 0.0)) {
    // No fitted curve carries the mean into the key: a key entry of its own.
    plot::Series m;
    m.label = mean_text(d.summary);
    m.color = kPopColor[0];
    m.x = {d.summary.mean / unit, d.summary.mean / unit};
    m.y = {0.0, 0.0};
    f.series.push_back(std::move(m));
  }
  f.x_range = std::pair{xlo / unit, xhi / unit};
  // The tallest bar or fitted peak below the top of the axis, with a tenth of room.
  f.y_range = std::pair{0.0, std::max(1.0, std::ceil(1.1 * ymax))};
  return f;
}

// ---------------------------------------------------------------------------------------
// Hamaker bar chart

std::vector<HamakerBar> hamaker_bars(const thesis::ThesisData& data, const thesis::Report& rep,
                                     const thesis::Report* campaign) {
  std::vector<HamakerBar> bars;
  std::map<std::string, std::size_t> at;
  for (const auto& c : rep.cells) {
    if (c.table != "3.6" && c.table != "3.7") continue;
    auto [it, fresh] = at.emplace(c.row, bars.size());
    if (fresh) {
      bars.emplace_back();
      bars.back().label = c.row;
    }
    HamakerBar& b = bars[it->second];
    if (c.column == "dmt") b.dmt = c.computed;
    else if (c.column == "dmt_u95") b.dmt_u95 = c.computed;
    else if (c.column == "jkr") b.jkr = c.computed;
    else if (c.column == "jkr_u95") b.jkr_u95 = c.computed;
  }
  if (campaign) {
    for (const auto& c : campaign->cells) {
      auto it = at.find(c.row);
      if (it == at.end() || (c.table != "3.6" && c.table != "3.7")) continue;
      if (c.column == "dmt") bars[it->second].campaign_dmt = c.computed;
      else if (c.column == "dmt_u95") bars[it->second].campaign_dmt_u95 = c.computed;
    }
  }
  // Literature values: the "reference" column of data/thesis/table_3_6_3_7_hamaker.csv.
  const thesis::CsvTable& t = data.published_3_6_3_7;
  const std::size_t cm = t.column("material"), cg = t.column("group"), ce = t.column("environment"),
                    ck = t.column("kind"), cr = t.column("reference");
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& cells = t.rows[r];
    const std::string row = cells[cm] + (cells[cg].empty() ? "" : "(" + cells[cg] + ")") + " " + cells[ce] +
                            " " + cells[ck];
    auto it = at.find(row);
    if (it == at.end() || cells[cr].empty()) continue;
    HamakerBar& b = bars[it->second];
    try {
      b.literature = units::parse_number(cells[cr], "reference");
    } catch (const InvalidArgument& e) {
      FileLocation w;
      w.line = t.lines[r];
      w.entry = "column 'reference'";
      throw ParseError(t.file, w, e.what());
    }
    const bool reference_material = cells[cm] == "mica" || cells[cm] == "silica" || cells[cm] == "calcite";
    b.literature_source =
        reference_material
            ? "Bergstrom (1996, 1997) via thesis Table 3.3 (" + cells[cm] + " against Si3N4)"
            : "literature value quoted by the thesis, Table " + std::string(cells[ce] == "air" ? "3.6" : "3.7") +
                  " (reference column)";
  }
  return bars;
}

plot::Figure hamaker_figure(const std::vector<HamakerBar>& bars, const std::string& title) {
  if (bars.empty()) throw InvalidArgument("Hamaker chart: no Hamaker constant to draw");
  plot::Figure f;
  f.title = !title.empty() ? title : "Hamaker constants against Si3N4 (thesis Tables 3.6/3.7), mean ± 95 %";
  f.x_label = "material, environment, constant";
  f.y_label = "Hamaker constant A (10⁻²⁰ J)";
  f.key = "top right";
  plot::Series dmt, jkr, camp, lit;
  dmt.label = "DMT (computed, ± 95 %)";
  dmt.style = plot::Style::boxes;
  dmt.color = "#0072B2";
  jkr.label = "JKR (computed, ± 95 %)";
  jkr.style = plot::Style::errorbars;
  jkr.color = "#D55E00";
  camp.label = "DMT from the campaign curves (± 95 %)";
  camp.style = plot::Style::errorbars;
  camp.color = "#009E73";
  lit.label = "literature";
  lit.style = plot::Style::points;
  lit.color = "#000000";
  lit.shape = plot::Shape::filled_diamond;
  lit.point_size = 1.3;
  double ymax = 0.0;
  for (std::size_t i = 0; i < bars.size(); ++i) {
    const auto& b = bars[i];
    const double x = static_cast<double>(i);
    f.x_categories.push_back(b.label);
    dmt.x.push_back(x);
    dmt.y.push_back(b.dmt);
    dmt.y_err.push_back(b.dmt_u95);
    ymax = std::max(ymax, b.dmt + b.dmt_u95);
    if (b.jkr) {
      jkr.x.push_back(x + 0.22);
      jkr.y.push_back(*b.jkr);
      jkr.y_err.push_back(b.jkr_u95.value_or(0.0));
      ymax = std::max(ymax, *b.jkr + b.jkr_u95.value_or(0.0));
    }
    if (b.campaign_dmt) {
      camp.x.push_back(x - 0.22);
      camp.y.push_back(*b.campaign_dmt);
      camp.y_err.push_back(b.campaign_dmt_u95.value_or(0.0));
      ymax = std::max(ymax, *b.campaign_dmt + b.campaign_dmt_u95.value_or(0.0));
    }
    if (b.literature) {
      lit.x.push_back(x);
      lit.y.push_back(*b.literature);
      ymax = std::max(ymax, *b.literature);
    }
  }
  f.series.push_back(std::move(dmt));
  if (!jkr.x.empty()) f.series.push_back(std::move(jkr));
  if (!camp.x.empty()) f.series.push_back(std::move(camp));
  if (!lit.x.empty()) f.series.push_back(std::move(lit));
  f.y_range = std::pair{0.0, 1.15 * ymax};
  return f;
}

// ---------------------------------------------------------------------------------------
// Force maps

MapQuantity parse_map_quantity(const std::string& t) {
  if (t == "pulloff" || t == "pull-off" || t == "adhesion") return MapQuantity::pulloff;
  if (t == "deflection" || t == "pulloff-deflection") return MapQuantity::pulloff_deflection;
  if (t == "snap-in" || t == "snapin") return MapQuantity::snap_in;
  if (t == "work" || t == "adhesion-work") return MapQuantity::adhesion_work;
  if (t == "slope" || t == "contact-slope") return MapQuantity::contact_slope;
  if (t == "modulus" || t == "youngs-modulus") return MapQuantity::modulus;
  if (t == "work-of-adhesion" || t == "work_of_adhesion") return MapQuantity::work_of_adhesion;
  throw InvalidArgument("--quantity: expected pulloff, deflection, snap-in, work or slope, found '" + t + "'");
}

const char* to_string(MapQuantity q) {
  switch (q) {
    case MapQuantity::pulloff: return "pulloff";
    case MapQuantity::pulloff_deflection: return "deflection";
    case MapQuantity::snap_in: return "snap-in";
    case MapQuantity::adhesion_work: return "work";
    case MapQuantity::contact_slope: return "slope";
    case MapQuantity::modulus: return "modulus";
    case MapQuantity::work_of_adhesion: return "work-of-adhesion";
  }
  return "pulloff";
}

ForceMapBuilder::ForceMapBuilder(MapQuantity q, adhesion::PulloffOptions o) : q_(q), o_(std::move(o)) {
  o_.validate();
}

ForceMapBuilder::Point ForceMapBuilder::place(const GridPosition& g, const std::string& source) {
  if (g.nx && !nx_) nx_ = g.nx;
  if (g.ny && !ny_) ny_ = g.ny;
  Point p;
  if (g.ix && g.iy) {
    p.ix = *g.ix;
    p.iy = *g.iy;
  } else if (g.nx && *g.nx > 0) {
    p.ix = g.index % *g.nx;
    p.iy = g.index / *g.nx;
  } else {
    throw InvalidArgument(fmt::format("force map: curve {} of '{}' has neither grid indices nor a grid size",
                                      g.index, source));
  }
  constexpr std::size_t kMaxSide = 4096;
  if (p.ix >= kMaxSide || p.iy >= kMaxSide)
    throw InvalidArgument(fmt::format("force map: grid index ({}, {}) beyond {} x {}", p.ix, p.iy, kMaxSide, kMaxSide));
  p.x_m = g.x_m;
  p.y_m = g.y_m;
  return p;
}

void ForceMapBuilder::record(const Point& p, const std::string& reason) {
  if (!reason.empty()) {
    ++failed_;
    auto it = std::find_if(reasons_.begin(), reasons_.end(), [&](const auto& r) { return r.first == reason; });
    if (it == reasons_.end()) reasons_.emplace_back(reason, 1);
    else ++it->second;
  }
  points_.push_back(p);
}

void ForceMapBuilder::add_value(const GridPosition& g, std::optional<double> value, const std::string& reason,
                                const std::string& source) {
  Point p = place(g, source);
  p.value = p.alt = value ? *value : kNaN;
  record(p, value ? std::string() : (reason.empty() ? std::string("no_value") : reason));
}

void ForceMapBuilder::add(const ForceCurve& c) {
  if (!c.meta.grid)
    throw InvalidArgument("force map: curve of '" + c.meta.source_file +
                          "' has no grid position (not a force-map curve)");
  Point p = place(*c.meta.grid, c.meta.source_file);
  std::string reason;
  if (q_ == MapQuantity::modulus || q_ == MapQuantity::work_of_adhesion) {
    const auto v = fitted_value(c, reason);
    p.value = p.alt = v ? *v : kNaN;
  } else try {
    const adhesion::PulloffResult r = adhesion::analyze_pulloff(c, o_);
    // Quantities that do not need the snap-off survive flags that concern it only.
    const bool need_dip = q_ == MapQuantity::pulloff || q_ == MapQuantity::pulloff_deflection ||
                          q_ == MapQuantity::adhesion_work;
    const std::uint32_t blocking = need_dip ? r.flags : (r.flags & ~(adhesion::kNoAdhesion | adhesion::kNoisyBaseline));
    std::optional<double> v, alt;
    switch (q_) {
      case MapQuantity::pulloff:
        v = r.pulloff_force_N;
        alt = r.pulloff_deflection_m;
        break;
      case MapQuantity::pulloff_deflection: v = alt = r.pulloff_deflection_m; break;
      case MapQuantity::snap_in:
        v = r.snap_in_force_N;
        alt = r.snap_in_deflection_m;
        break;
      case MapQuantity::adhesion_work:
        v = alt = r.adhesion_work_J;
        break;
      case MapQuantity::contact_slope: v = alt = r.contact_slope; break;
      case MapQuantity::modulus:
      case MapQuantity::work_of_adhesion: break;  // fitted_value
    }
    if (blocking != 0) {
      for (const auto& n : adhesion::flag_names(blocking)) reason += (reason.empty() ? "" : "+") + n;
    } else if (!alt) {
      reason = q_ == MapQuantity::snap_in ? "no_snap_in"
               : q_ == MapQuantity::adhesion_work ? "no_spring_constant"
                                                  : "no_value";
    }
    p.value = reason.empty() && v ? *v : kNaN;
    p.alt = reason.empty() ? *alt : kNaN;
  } catch (const MissingMetadata& e) {
    reason = "missing calibration";
    p.value = p.alt = kNaN;
  }
  record(p, reason);
}

std::optional<double> ForceMapBuilder::fitted_value(const ForceCurve& c, std::string& reason) const {
  try {
    const fit::Result r = fit::fit_curve(c, fit_);
    if (!r.converged) {
      reason = "fit_not_converged";
      return std::nullopt;
    }
    if (q_ == MapQuantity::modulus) return r.youngs_modulus_Pa.value;
    if (r.work_of_adhesion_J_per_m2) return r.work_of_adhesion_J_per_m2->value;
    reason = "no_work_of_adhesion (fit dmt or jkr)";
  } catch (const MissingMetadata&) {
    reason = "missing calibration";
  } catch (const InvalidArgument&) {
    reason = "fit_failed";
  }
  return std::nullopt;
}

bool ForceMapBuilder::force() const {
  if (q_ != MapQuantity::pulloff && q_ != MapQuantity::snap_in) return false;
  bool any = false;
  for (const auto& p : points_) {
    if (std::isnan(p.alt)) continue;
    if (std::isnan(p.value)) return false;
    any = true;
  }
  return any;
}

std::size_t ForceMapBuilder::nx() const {
  std::size_t n = nx_.value_or(0);
  for (const auto& p : points_) n = std::max(n, p.ix + 1);
  return n;
}

std::size_t ForceMapBuilder::ny() const {
  std::size_t n = ny_.value_or(0);
  for (const auto& p : points_) n = std::max(n, p.iy + 1);
  return n;
}

double ForceMapBuilder::value(std::size_t ix, std::size_t iy) const {
  const bool f = force();
  const bool alt = (q_ == MapQuantity::pulloff || q_ == MapQuantity::snap_in) && !f;
  double v = kNaN;
  for (const auto& p : points_)  // the last curve at a cell wins
    if (p.ix == ix && p.iy == iy) v = alt ? p.alt : p.value;
  return v;
}

std::size_t ForceMapBuilder::missing() const {
  const std::size_t cells = nx() * ny();
  std::vector<char> seen(cells, 0);
  for (const auto& p : points_) seen[p.iy * nx() + p.ix] = 1;
  return static_cast<std::size_t>(std::count(seen.begin(), seen.end(), 0));
}

std::string ForceMapBuilder::note() const {
  std::string s;
  if (failed_ > 0) {
    s = fmt::format("{} of {} curves failed the analysis and are blank cells (", failed_, points_.size());
    for (std::size_t i = 0; i < reasons_.size(); ++i)
      s += fmt::format("{}{} {}", i ? ", " : "", reasons_[i].first, reasons_[i].second);
    s += ")";
  }
  if (const std::size_t m = points_.empty() ? 0 : missing(); m > 0)
    s += fmt::format("{}{} of {} grid cells have no curve", s.empty() ? "" : "; ", m, nx() * ny());
  return s;
}

plot::HeatMap ForceMapBuilder::heat_map(const std::string& title) const {
  if (points_.empty()) throw InvalidArgument("force map: no curve");
  plot::HeatMap m;
  m.nx = nx();
  m.ny = ny();
  const bool f = force();
  const bool alt = (q_ == MapQuantity::pulloff || q_ == MapQuantity::snap_in) && !f;
  double unit = 1e-9;
  switch (q_) {
    case MapQuantity::pulloff:
      m.colorbar_label = f ? "pull-off force F (nN)" : "pull-off deflection delta (nm)";
      break;
    case MapQuantity::pulloff_deflection: m.colorbar_label = "pull-off deflection delta (nm)"; break;
    case MapQuantity::snap_in: m.colorbar_label = f ? "snap-in force (nN)" : "snap-in deflection (nm)"; break;
    case MapQuantity::adhesion_work:
      m.colorbar_label = "adhesion work W (fJ)";
      unit = 1e-15;
      break;
    case MapQuantity::contact_slope:
      m.colorbar_label = "contact slope dd/dz (-)";
      unit = 1.0;
      break;
    case MapQuantity::modulus:
      m.colorbar_label = fmt::format("Young's modulus E, {} fit (kPa)", fit::to_string(fit_.model));
      unit = 1e3;
      break;
    case MapQuantity::work_of_adhesion:
      m.colorbar_label = fmt::format("work of adhesion W, {} fit (mJ/m^2)", fit::to_string(fit_.model));
      unit = 1e-3;
      break;
  }
  m.values.assign(m.nx * m.ny, kNaN);
  for (const auto& p : points_) m.values[p.iy * m.nx + p.ix] = (alt ? p.alt : p.value) / unit;
  // Stage coordinates (um) when every curve has them: cell (0, 0) and the spacing from the
  // extreme positions; else grid indices.
  const bool positions = std::all_of(points_.begin(), points_.end(), [](const Point& p) { return p.x_m && p.y_m; });
  if (positions) {
    auto span = [&](bool x) {
      double lo = INFINITY, hi = -INFINITY;
      std::size_t ilo = 0, ihi = 0;
      for (const auto& p : points_) {
        const double v = x ? *p.x_m : *p.y_m;
        const std::size_t i = x ? p.ix : p.iy;
        if (v < lo) { lo = v; ilo = i; }
        if (v > hi) { hi = v; ihi = i; }
      }
      const double step = ihi != ilo ? (hi - lo) / (static_cast<double>(ihi) - static_cast<double>(ilo)) : 1e-6;
      return std::pair{lo - step * static_cast<double>(ilo), step};
    };
    const auto [x0, dx] = span(true);
    const auto [y0, dy] = span(false);
    if (dx > 0 && dy > 0) {
      m.x0 = x0 * 1e6;
      m.dx = dx * 1e6;
      m.y0 = y0 * 1e6;
      m.dy = dy * 1e6;
      m.x_label = "stage position x (µm)";
      m.y_label = "stage position y (µm)";
    }
  }
  if (m.x_label.empty()) {
    m.x0 = m.y0 = 0.0;
    m.dx = m.dy = 1.0;
    m.x_label = "grid column ix (-)";
    m.y_label = "grid row iy (-)";
  }
  m.title = !title.empty() ? title : fmt::format("{} map ({} x {})", to_string(q_), m.nx, m.ny);
  return m;
}

}  // namespace afm::figures
