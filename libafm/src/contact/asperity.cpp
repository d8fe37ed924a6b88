// Probe geometry: equivalent asperity radius, paraboloid asperity fits on a height map,
// tip radius from parabola fits to cross-sections.
#include "afm/asperity.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/units.hpp"
#include "core/t_quantile.hpp"
#include "core/text.hpp"

namespace afm::asperity {

namespace {

std::string slurp(const std::string& path, const char* what) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ParseError(path, {}, std::string(what) + ": cannot read the file (" + ec.message() + ")");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(path, {}, std::string(what) + ": cannot open the file");
  std::string text;
  text.resize(static_cast<std::size_t>(size));
  f.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<std::size_t>(f.gcount()));
  return text;
}

char guess_delimiter(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return ',';
  if (line.find(';') != std::string_view::npos) return ';';
  return ' ';
}

// "key: value" or "key = value" in a '#' header line; false when the line is not one.
bool header_pair(std::string_view line, std::string& key, std::string& value) {
  line.remove_prefix(1);
  line = text::trim(line);
  std::size_t sep = line.find_first_of(":=");
  if (sep == std::string_view::npos) return false;
  key = std::string(text::trim(line.substr(0, sep)));
  value = std::string(text::trim(line.substr(sep + 1)));
  std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
  return true;
}

double length_unit_factor(const std::string& unit, const std::string& file, std::size_t line) {
  try {
    const units::Unit u = units::parse_unit(unit);
    if (!(u.dimension == units::dim::length)) {
      throw InvalidArgument("unit '" + unit + "' is not a length unit");
    }
    return u.factor;
  } catch (const InvalidArgument& e) {
    FileLocation w;
    w.line = line;
    throw ParseError(file, w, std::string("expected a length unit: ") + e.what());
  }
}

}  // namespace

EquivalentRadius equivalent_radius(std::span<const double> radii, std::span<const double> u) {
  if (radii.empty()) throw InvalidArgument("equivalent radius: no asperity radii given");
  if (!u.empty() && u.size() != radii.size()) {
    throw InvalidArgument(fmt::format("equivalent radius: {} radii but {} uncertainties",
                                      radii.size(), u.size()));
  }
  double ss = 0.0;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    if (!(radii[i] > 0.0) || !std::isfinite(radii[i])) {
      throw InvalidArgument(fmt::format(
          "equivalent radius: radius {} = {:.6g} nm. Violated constraint: radius > 0", i + 1,
          radii[i] / 1e-9));
    }
    if (!u.empty() && !(u[i] >= 0.0)) {
      throw InvalidArgument(fmt::format(
          "equivalent radius: uncertainty {} = {:.6g} nm. Violated constraint: u >= 0", i + 1,
          u[i] / 1e-9));
    }
    ss += radii[i] * radii[i];
  }
  EquivalentRadius r;
  r.radius_m = std::sqrt(ss);  // thesis eq. 3.10
  double var = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    const double c = radii[i] / r.radius_m;  // dR_eq/dR_i
    var += c * c * u[i] * u[i];
  }
  r.uncertainty_m = std::sqrt(var);
  return r;
}

ParabolaFit fit_parabola(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) {
    throw InvalidArgument(fmt::format("parabola fit: {} x values and {} y values", x.size(), y.size()));
  }
  if (x.size() < 3) {
    throw InvalidArgument(fmt::format("parabola fit: needs at least 3 points, found {}", x.size()));
  }
  const auto n = static_cast<Eigen::Index>(x.size());
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double scale = 0.0;
  for (double v : x) scale = std::max(scale, std::abs(v - mean));
  if (!(scale > 0.0)) throw InvalidArgument("parabola fit: all x values are equal");
  Eigen::MatrixXd m(n, 3);
  Eigen::VectorXd rhs(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = (x[static_cast<std::size_t>(i)] - mean) / scale;
    m(i, 0) = u * u;
    m(i, 1) = u;
    m(i, 2) = 1.0;
    rhs(i) = y[static_cast<std::size_t>(i)];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(m);
  if (qr.rank() < 3) throw InvalidArgument("parabola fit: fewer than 3 distinct x values");
  const Eigen::Vector3d p = qr.solve(rhs);
  {
    // Curvature indistinguishable from rounding: a straight profile has no radius.
    const auto [ylo, yhi] = std::minmax_element(y.begin(), y.end());
    const double ref = std::max({std::abs(p(1)), *yhi - *ylo, std::abs(p(2))});
    if (!(std::abs(p(0)) > 1e-10 * ref)) {
      throw InvalidArgument("parabola fit: the profile is straight (no curvature, a = 0)");
    }
  }
  ParabolaFit f;
  // Back from u = (x - mean)/scale to x.
  f.a = p(0) / (scale * scale);
  f.b = p(1) / scale - 2.0 * p(0) * mean / (scale * scale);
  f.c = p(0) * mean * mean / (scale * scale) - p(1) * mean / scale + p(2);
  if (!(f.a != 0.0) || !std::isfinite(f.a)) throw InvalidArgument("parabola fit: the profile is straight (a = 0)");
  f.radius_m = 1.0 / (2.0 * std::abs(f.a));
  f.apex_x_m = -f.b / (2.0 * f.a);
  f.peak = f.a < 0.0;
  f.points = x.size();
  const Eigen::VectorXd res = m * p - rhs;
  f.rms_residual_m = std::sqrt(res.squaredNorm() / static_cast<double>(n));
  return f;
}

std::vector<Profile> read_profiles(const std::string& path, const std::string& default_unit) {
  const std::string text = slurp(path, "profiles");
  text::require_text(text, path, "profiles");
  text::LineCursor cur(text);
  std::string_view line;
  std::vector<Profile> out;
  Profile p;
  double factor = length_unit_factor(default_unit, path, 0);
  std::vector<std::string_view> cells;
  auto flush = [&] {
    if (!p.x_m.empty()) out.push_back(std::move(p));
    p = Profile{};
  };
  while (cur.next(line)) {
    line = text::trim(line);
    if (line.empty()) {
      flush();
      continue;
    }
    if (line.front() == '#') {
      std::string key, value;
      std::string_view rest = text::trim(line.substr(1));
      if (rest.starts_with("profile")) {
        flush();
        p.name = std::string(text::trim(rest.substr(7)));
      } else if (header_pair(line, key, value) && key == "unit") {
        factor = length_unit_factor(value, path, cur.line_number());
      }
      continue;
    }
    text::split_cells(line, guess_delimiter(line), cells);
    if (cells.size() < 2) {
      FileLocation w;
      w.line = cur.line_number();
      throw ParseError(path, w, fmt::format("expected two columns (x y), found {}", cells.size()));
    }
    p.x_m.push_back(text::number_cell(cells[0], path, cur.line_number(), 1, "x") * factor);
    p.y_m.push_back(text::number_cell(cells[1], path, cur.line_number(), 2, "y") * factor);
  }
  flush();
  if (out.empty()) throw ParseError(path, {}, "profiles: no data lines found");
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out[i].name.empty()) out[i].name = fmt::format("profile {}", i + 1);
  return out;
}

void TipRadiusOptions::validate() const {
  if (!(apex_height_m >= 0.0) || !std::isfinite(apex_height_m)) {
    throw InvalidArgument(fmt::format(
        "TipRadiusOptions::apex_height_m = {}. Violated constraint: apex_height_m >= 0", apex_height_m));
  }
}

TipRadiusResult tip_radius(const std::vector<Profile>& profiles, const TipRadiusOptions& o) {
  o.validate();
  if (profiles.empty()) throw InvalidArgument("tip radius: no profiles");
  TipRadiusResult r;
  for (const auto& p : profiles) {
    ParabolaFit f;
    try {
      f = fit_parabola(p.x_m, p.y_m);
      if (o.apex_height_m > 0.0) {
        std::vector<double> xs, ys;
        const double top = f.peak ? *std::max_element(p.y_m.begin(), p.y_m.end())
                                  : *std::min_element(p.y_m.begin(), p.y_m.end());
        for (std::size_t i = 0; i < p.x_m.size(); ++i) {
          if (std::abs(p.y_m[i] - top) <= o.apex_height_m) {
            xs.push_back(p.x_m[i]);
            ys.push_back(p.y_m[i]);
          }
        }
        f = fit_parabola(xs, ys);
      }
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("tip radius, " + p.name + ": " + e.what());
    }
    r.names.push_back(p.name);
    r.fits.push_back(f);
  }
  const double n = static_cast<double>(r.fits.size());
  double lo = r.fits[0].radius_m, hi = lo, sum = 0.0;
  for (const auto& f : r.fits) {
    sum += f.radius_m;
    lo = std::min(lo, f.radius_m);
    hi = std::max(hi, f.radius_m);
  }
  r.mean_radius_m = sum / n;
  if (r.fits.size() > 1) {
    double ss = 0.0;
    for (const auto& f : r.fits) ss += (f.radius_m - r.mean_radius_m) * (f.radius_m - r.mean_radius_m);
    r.std_radius_m = std::sqrt(ss / (n - 1.0));
    r.ci95_radius_m = t_quantile(0.95, n - 1.0) * r.std_radius_m / std::sqrt(n);
  }
  r.spread_rel = (hi - lo) / r.mean_radius_m;
  return r;
}

HeightMap read_height_matrix(const std::string& path, const HeightMapReadOptions& o) {
  const std::string text = slurp(path, "height matrix");
  text::require_text(text, path, "height matrix");
  text::LineCursor cur(text);
  std::string_view line;
  std::optional<double> px, py;
  std::string height_unit = "nm";
  std::size_t unit_line = 0;
  HeightMap map;
  std::vector<std::string_view> cells;
  std::vector<double> raw;
  while (cur.next(line)) {
    line = text::trim(line);
    if (line.empty()) continue;
    if (line.front() == '#') {
      std::string key, value;
      if (!header_pair(line, key, value)) continue;
      auto length = [&](const std::string& v) {
        try {
          return units::parse_quantity(v, units::dim::length, key);
        } catch (const InvalidArgument& e) {
          FileLocation w;
          w.line = cur.line_number();
          throw ParseError(path, w, e.what());
        }
      };
      if (key == "pixel_size") px = py = length(value);
      else if (key == "pixel_size_x") px = length(value);
      else if (key == "pixel_size_y") py = length(value);
      else if (key == "height_unit") {
        height_unit = value;
        unit_line = cur.line_number();
      }
      continue;
    }
    text::split_cells(line, guess_delimiter(line), cells);
    if (map.nx == 0) map.nx = cells.size();
    if (cells.size() != map.nx) {
      FileLocation w;
      w.line = cur.line_number();
      throw ParseError(path, w, fmt::format("height matrix: row {} has {} values, the first row has {}",
                                            map.ny + 1, cells.size(), map.nx));
    }
    for (std::size_t c = 0; c < cells.size(); ++c)
      raw.push_back(text::number_cell(cells[c], path, cur.line_number(), c + 1, "height"));
    ++map.ny;
  }
  if (!o.height_unit.empty()) {
    height_unit = o.height_unit;
    unit_line = 0;
  }
  if (o.pixel_size_m) px = py = o.pixel_size_m;
  if (!px || !py) throw MissingMetadata("pixel size", "--pixel-size", path);
  if (!(*px > 0.0) || !(*py > 0.0)) {
    throw InvalidArgument(fmt::format("height matrix {}: pixel size must be positive", path));
  }
  if (map.nx < 3 || map.ny < 3) {
    throw ParseError(path, {}, fmt::format("height matrix: expected at least 3 x 3 values, found {} x {}",
                                           map.nx, map.ny));
  }
  const double f = length_unit_factor(height_unit, path, unit_line);
  map.pixel_x_m = *px;
  map.pixel_y_m = *py;
  map.z_m.resize(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) map.z_m[i] = raw[i] * f;
  return map;
}

void PeakOptions::validate() const {
  if (neighbourhood_px < 1) throw InvalidArgument("PeakOptions::neighbourhood_px = 0. Violated constraint: >= 1");
  if (fit_radius_px < 2) {
    throw InvalidArgument(fmt::format(
        "PeakOptions::fit_radius_px = {}. Violated constraint: fit_radius_px >= 2 (6 parameters)",
        fit_radius_px));
  }
  if (!(min_prominence_m >= 0.0)) throw InvalidArgument("PeakOptions::min_prominence_m must be >= 0");
  if (max_peaks < 1) throw InvalidArgument("PeakOptions::max_peaks = 0. Violated constraint: >= 1");
}

AsperityScanResult find_asperities(const HeightMap& map, const PeakOptions& o) {
  o.validate();
  if (map.z_m.size() != map.nx * map.ny || map.nx < 3 || map.ny < 3) {
    throw InvalidArgument("find_asperities: the height map is empty or inconsistent");
  }
  const auto [zmin, zmax] = std::minmax_element(map.z_m.begin(), map.z_m.end());
  const double prominence = o.min_prominence_m > 0.0 ? o.min_prominence_m : 0.05 * (*zmax - *zmin);
  const long w = static_cast<long>(o.neighbourhood_px);
  const long fr = static_cast<long>(o.fit_radius_px);
  const long nx = static_cast<long>(map.nx), ny = static_cast<long>(map.ny);
  auto z = [&](long ix, long iy) { return map.z_m[static_cast<std::size_t>(iy * nx + ix)]; };

  struct Candidate {
    long ix, iy;
    double z;
  };
  std::vector<Candidate> peaks;
  for (long iy = 0; iy < ny; ++iy) {
    for (long ix = 0; ix < nx; ++ix) {
      const double c = z(ix, iy);
      bool is_max = true;
      for (long dy = -w; dy <= w && is_max; ++dy) {
        for (long dx = -w; dx <= w; ++dx) {
          const long jx = ix + dx, jy = iy + dy;
          if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= nx || jy >= ny) continue;
          const double v = z(jx, jy);
          // Strictly higher than earlier pixels, not lower than later ones: one pixel per plateau.
          const bool earlier = jy < iy || (jy == iy && jx < ix);
          if (earlier ? v >= c : v > c) {
            is_max = false;
            break;
          }
        }
      }
      if (is_max) peaks.push_back({ix, iy, c});
    }
  }
  std::sort(peaks.begin(), peaks.end(), [](const Candidate& a, const Candidate& b) { return a.z > b.z; });

  AsperityScanResult r;
  for (const auto& pk : peaks) {
    if (r.asperities.size() >= o.max_peaks) break;
    const std::string where = fmt::format("peak at pixel ({}, {})", pk.ix, pk.iy);
    if (pk.ix < fr || pk.iy < fr || pk.ix + fr >= nx || pk.iy + fr >= ny) {
      r.skipped.push_back(where + ": too close to the edge for the fit disc");
      continue;
    }
    std::vector<std::array<double, 3>> pts;  // (u, v, z) in pixels
    double lowest = pk.z;
    for (long dy = -fr; dy <= fr; ++dy)
      for (long dx = -fr; dx <= fr; ++dx)
        if (dx * dx + dy * dy <= fr * fr) {
          const double v = z(pk.ix + dx, pk.iy + dy);
          pts.push_back({static_cast<double>(dx), static_cast<double>(dy), v});
          lowest = std::min(lowest, v);
        }
    if (pk.z - lowest < prominence) {
      continue;  // noise or a shoulder, not an asperity: below the prominence threshold
    }
    const auto n = static_cast<Eigen::Index>(pts.size());
    Eigen::MatrixXd m(n, 6);
    Eigen::VectorXd rhs(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& p = pts[static_cast<std::size_t>(i)];
      m.row(i) << 1.0, p[0], p[1], p[0] * p[0], p[0] * p[1], p[1] * p[1];
      rhs(i) = p[2] - pk.z;
    }
    const Eigen::VectorXd c = m.colPivHouseholderQr().solve(rhs);
    const double dx = map.pixel_x_m, dy = map.pixel_y_m;
    Eigen::Matrix2d h;
    h << 2.0 * c(3) / (dx * dx), c(4) / (dx * dy), c(4) / (dx * dy), 2.0 * c(5) / (dy * dy);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(h);
    const double k1 = es.eigenvalues()(0), k2 = es.eigenvalues()(1);
    if (!(k1 < 0.0 && k2 < 0.0)) {
      r.skipped.push_back(where + ": the fitted surface is not a cap (not curved down both ways)");
      continue;
    }
    // Apex: gradient zero, in pixel units.
    Eigen::Matrix2d hp;
    hp << 2.0 * c(3), c(4), c(4), 2.0 * c(5);
    const Eigen::Vector2d apex = hp.ldlt().solve(Eigen::Vector2d(-c(1), -c(2)));
    if (apex.norm() > static_cast<double>(fr)) {
      r.skipped.push_back(where + ": the fitted apex lies outside the fit disc");
      continue;
    }
    Asperity a;
    a.ix = static_cast<std::size_t>(pk.ix);
    a.iy = static_cast<std::size_t>(pk.iy);
    a.x_m = (static_cast<double>(pk.ix) + apex(0)) * dx;
    a.y_m = (static_cast<double>(pk.iy) + apex(1)) * dy;
    const double u = apex(0), v = apex(1);
    a.height_m = pk.z + c(0) + c(1) * u + c(2) * v + c(3) * u * u + c(4) * u * v + c(5) * v * v;
    a.radius_min_m = -1.0 / k1;  // k1 the most negative: the smallest radius
    a.radius_max_m = -1.0 / k2;
    a.radius_m = -2.0 / (k1 + k2);
    a.rms_residual_m = std::sqrt((m * c - rhs).squaredNorm() / static_cast<double>(n));
    r.asperities.push_back(a);
  }
  if (!r.asperities.empty()) {
    std::vector<double> radii;
    for (const auto& a : r.asperities) radii.push_back(a.radius_m);
    r.equivalent = equivalent_radius(radii);
  }
  return r;
}

}  // namespace afm::asperity
