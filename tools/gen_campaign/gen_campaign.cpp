// afm_gen_campaign --out DIR [--seed N]: writes the data/thesis-campaign/ curves.
//
// Synthetic stand-ins for the dry-air pull-off campaign against a Si3N4 probe of Lomboy
// (2012), thesis Table 3.4 (means, k, R) and appendix A (SDs). For each material the
// pull-off deflections are drawn from a normal distribution and then standardised so
// that the set's sample mean and SD (n - 1) are exactly the thesis values; each value
// becomes one curve (afm::adhesion::synthetic_curve) with its own baseline offset, tilt,
// noise, snap-in and contact slope, written as a gzipped native-format file.
// Reproducible: the same seed gives the same bytes (mt19937_64 and a Box-Muller normal
// are fully specified; gzip headers carry no time stamp).
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/io.hpp"
#include "afm/stats.hpp"

namespace {

struct Material {
  const char* sample;
  const char* group;   // "" or the thesis' PC group
  std::size_t n;
  double mean_nm;      // Table 3.4
  double sd_nm;        // appendix A, or implied by the Table 3.4 interval (see main)
  double k_N_per_m;    // Table 3.4
  double radius_nm;    // Table 3.4
  double hamaker_1e20; // Table 3.3 literature value (0: not known)
  double E_GPa, nu;    // Table 3.3 (0: not known)
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : eng_(seed) {}
  double uniform() { return (static_cast<double>(eng_() >> 11) + 0.5) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    return r * std::cos(6.283185307179586 * uniform());
  }
  std::uint64_t next() { return eng_(); }

 private:
  std::mt19937_64 eng_;
};

void write_gz(const std::filesystem::path& path, const std::string& text) {
  gzFile f = gzopen(path.string().c_str(), "wb9");
  if (f == nullptr) throw std::runtime_error("cannot write " + path.string());
  if (gzwrite(f, text.data(), static_cast<unsigned>(text.size())) != static_cast<int>(text.size())) {
    gzclose(f);
    throw std::runtime_error("error writing " + path.string());
  }
  if (gzclose(f) != Z_OK) throw std::runtime_error("error closing " + path.string());
}

// --force-map DIR: the 8 x 8 synthetic force map of data/samples/force-map-8x8/ (one
// native file per grid point, grid_ix/grid_iy/position_x/position_y metadata, 0.5 um
// pitch). Known adhesion pattern: pull-off deflection 40 nm on the
// central 4 x 4 cells (centres within 2.5 cells of (3.5, 3.5): a "particle"), 10 nm elsewhere; cell (7, 0) has no adhesion
// (pull-off 0: the analysis flags no_adhesion) and cell (0, 7) has no retract segment
// (segment_missing), so a map shows two failed (NaN) cells.
int write_force_map(const std::filesystem::path& out, std::uint64_t seed) {
  std::filesystem::create_directories(out);
  Rng rng(seed);
  constexpr std::size_t n = 8;
  for (std::size_t iy = 0; iy < n; ++iy) {
    for (std::size_t ix = 0; ix < n; ++ix) {
      const double rx = static_cast<double>(ix) - 3.5, ry = static_cast<double>(iy) - 3.5;
      const bool particle = rx * rx + ry * ry <= 2.5 * 2.5;
      afm::adhesion::SyntheticCurveSpec spec;
      spec.points_per_segment = 300;
      spec.spring_constant_N_per_m = 0.485;
      spec.pulloff_deflection_m = (ix == 7 && iy == 0) ? 0.0 : (particle ? 40e-9 : 10e-9);
      spec.retract = !(ix == 0 && iy == 7);
      spec.snap_in_deflection_m = 3e-9;
      spec.noise_m = 0.1e-9;
      auto curve = afm::adhesion::synthetic_curve(spec, rng.next());
      afm::GridPosition g;
      g.index = iy * n + ix;
      g.ix = ix;
      g.iy = iy;
      g.nx = n;
      g.ny = n;
      g.x_m = 0.5e-6 * static_cast<double>(ix);
      g.y_m = 0.5e-6 * static_cast<double>(iy);
      curve.meta.grid = g;
      curve.meta.tip_radius_m = 20e-9;
      curve.meta.probe = "Si3N4";
      curve.meta.sample = "synthetic map";
      curve.meta.environment = "air";
      curve.meta.extra["note"] = fmt::format(
          "afm_gen_campaign --force-map seed {}; generated pull-off deflection {} nm", seed,
          spec.pulloff_deflection_m * 1e9);
      std::ostringstream text;
      afm::io::write_native(curve, text);
      write_gz(out / fmt::format("map_{}_{}.csv.gz", ix, iy), text.str());
    }
  }
  std::cout << "wrote " << n * n << " force-map curves to " << out.string() << " (seed " << seed << ")\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path out, force_map;
  std::uint64_t seed = 2012;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--force-map" && i + 1 < argc) force_map = argv[++i];
    else if (a == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
    else {
      std::cerr << "usage: afm_gen_campaign --out DIR [--seed N] | --force-map DIR [--seed N]\n";
      return 1;
    }
  }
  if (!force_map.empty()) return write_force_map(force_map, seed);
  if (out.empty()) {
    std::cerr << "usage: afm_gen_campaign --out DIR [--seed N]\n";
    return 1;
  }
  // SD implied by a 95 % half-width u with n = 75, Student t: sd = u sqrt(n) / t(0.975, 74).
  const double t74 = afm::stats::t_quantile_975(74);
  auto implied = [&](double u95) { return u95 * std::sqrt(75.0) / t74; };
  // n: 75 where the thesis gives no n; calcite 40 (appendix A matches z = 1.96 with n = 40);
  // PC 30 + 30 (appendix A matches Student t with n = 30).
  const std::vector<Material> materials = {
      {"mica", "", 75, 104.54, implied(1.40), 0.485, 76.98, 12.80, 70.7, 0.25},
      {"silica", "", 75, 30.23, implied(1.17), 0.485, 19.70, 10.38, 72.4, 0.17},
      {"calcite", "", 40, 21.02, 3.68, 0.485, 19.70, 12.90, 75.0, 0.30},
      {"PC", "A", 30, 116.33, 16.24, 0.485, 38.30, 0.0, 0.0, 0.0},
      {"PC", "B", 30, 36.93, 3.69, 0.485, 38.30, 0.0, 0.0, 0.0},
      {"GGBFS", "", 75, 20.29, implied(0.46), 0.200, 12.84, 0.0, 0.0, 0.0},
  };
  std::filesystem::create_directories(out);
  Rng rng(seed);
  struct Planned {
    const Material* m;
    double delta_nm;
  };
  // Draw and standardise per material (and PC group).
  std::vector<std::vector<Planned>> per_sample;
  std::vector<std::string> sample_names;
  for (const auto& m : materials) {
    std::vector<double> x(m.n);
    for (auto& v : x) v = rng.normal();
    const auto s = afm::stats::summarize(x);
    std::vector<Planned> p;
    for (double v : x) p.push_back({&m, m.mean_nm + m.sd_nm * (v - s.mean) / s.sd});
    if (!sample_names.empty() && sample_names.back() == m.sample) {
      auto& prev = per_sample.back();
      prev.insert(prev.end(), p.begin(), p.end());
    } else {
      sample_names.emplace_back(m.sample);
      per_sample.push_back(std::move(p));
    }
  }
  std::size_t files = 0;
  for (std::size_t si = 0; si < per_sample.size(); ++si) {
    auto& list = per_sample[si];
    // PC: the groups were measured at mixed sites; interleave them (Fisher-Yates).
    for (std::size_t i = list.size(); i > 1; --i)
      std::swap(list[i - 1], list[static_cast<std::size_t>(rng.next() % i)]);
    for (std::size_t ci = 0; ci < list.size(); ++ci) {
      const Material& m = *list[ci].m;
      const double delta = list[ci].delta_nm * 1e-9;
      afm::adhesion::SyntheticCurveSpec spec;
      spec.points_per_segment = 600;
      spec.spring_constant_N_per_m = m.k_N_per_m;
      spec.pulloff_deflection_m = delta;
      spec.snap_in_deflection_m = (0.12 * list[ci].delta_nm + rng.uniform(1.0, 3.0)) * 1e-9;
      spec.contact_slope = rng.uniform(0.96, 1.0);
      spec.trigger_deflection_m = rng.uniform(20.0, 40.0) * 1e-9;
      spec.baseline_length_m = rng.uniform(250.0, 350.0) * 1e-9;
      spec.offset_m = rng.uniform(-20.0, 20.0) * 1e-9;
      spec.retract_offset_m = 0.2e-9 * rng.normal();
      spec.tilt = rng.uniform(-0.02, 0.02);
      spec.noise_m = rng.uniform(0.08, 0.14) * 1e-9;
      spec.z_start_m = rng.uniform(-50.0, 50.0) * 1e-9;
      const auto curve = afm::adhesion::synthetic_curve(spec, rng.next());
      std::string text = "# afm-curve: 1\n";
      text += fmt::format("# spring_constant: {} N/m\n", m.k_N_per_m);
      text += fmt::format("# tip_radius: {} nm\n", m.radius_nm);
      text += "# velocity: 1 um/s\n# probe: Si3N4\n";
      text += fmt::format("# sample: {}\n# environment: air\n", m.sample);
      if (*m.group) text += fmt::format("# group: {}\n", m.group);
      if (m.hamaker_1e20 > 0) text += fmt::format("# hamaker: {}e-20 J\n", m.hamaker_1e20);
      text += "# cutoff_distance: 0.165 nm\n";
      if (m.E_GPa > 0)
        text += fmt::format("# youngs_modulus: {} GPa\n# poisson_ratio: {}\n", m.E_GPa, m.nu);
      text += "# probe_youngs_modulus: 280 GPa\n# probe_poisson_ratio: 0.2\n";
      text += fmt::format(
          "# note: synthetic stand-in for Lomboy (2012) Table 3.4, afm_gen_campaign seed {}; "
          "generated pull-off deflection {:.4f} nm\n",
          seed, list[ci].delta_nm);
      text += "segment,z_nm,deflection_nm\n";
      for (const auto& seg : curve.segments) {
        const char* label = seg.kind == afm::SegmentKind::approach ? "approach" : "retract";
        for (std::size_t i = 0; i < seg.size(); ++i)
          text += fmt::format("{},{:.3f},{:.4f}\n", label, seg.z_m[i] * 1e9, seg.deflection[i] * 1e9);
      }
      write_gz(out / fmt::format("{}_{:03d}.csv.gz", sample_names[si], ci + 1), text);
      ++files;
    }
  }
  std::cout << "wrote " << files << " curves to " << out.string() << " (seed " << seed << ")\n";
  return 0;
}
