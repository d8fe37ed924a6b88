// afm pulloff FILES...: pull-off deflection and force of every curve (baseline, contact
// point, snap-off, snap-in, adhesion work, flags), then per-group statistics with a 95 %
// interval of the mean and Gaussian-mixture populations. Streams curves one at a time;
// files are spread over the cores (one file: a reader thread feeds an analysis thread).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "afm/stats.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "curve_identity.hpp"
#include "progress.hpp"

namespace afm::cli {

namespace {

struct PulloffCmdOptions {
  InputOptions in;
  std::string group_by = "sample";
  bool json = false, csv = false, per_curve = false, quiet = false;
  std::string coverage = "t";
  std::string populations = "auto";
  std::string contact_method = "rov";
  std::string baseline = "auto";
  double baseline_fraction = baseline::Options{}.fraction;
  unsigned threads = 0;
};

struct CurveRecord {
  std::string file;
  std::size_t index = 0;
  std::string group;
  adhesion::PulloffResult r;
  std::optional<double> tip_radius_m, hamaker_J, cutoff_m;
  /// The moduli the file states (sample and probe), for `afm hamaker --from-pulloff`.
  std::optional<double> youngs_modulus_Pa, poisson_ratio, probe_youngs_modulus_Pa, probe_poisson_ratio;
  std::string population;
  CurveId id;             ///< data + calibration identity (duplicates)
  bool analysed = true;   ///< false: another occurrence of the same curve was analysed
  std::vector<std::string> warnings;  ///< the reader's warnings (ForceCurve::warnings)
  std::optional<GridPosition> grid;   ///< where a map curve sits (grid index, stage position)
};

struct FileOutput {
  std::vector<CurveRecord> curves;
  std::vector<FileError> errors;
};

// A curve another file (or an earlier curve) already brought is not analysed again:
// drop_duplicates() keeps its first occurrence in input order.
CurveRecord make_record(const std::string& file, std::size_t index, const ForceCurve& c,
                        const adhesion::PulloffOptions& po, const std::vector<std::string>& fields,
                        CurveClaims& claims) {
  CurveRecord rec;
  rec.file = file;
  rec.index = index;
  rec.group = group_key(fields, file, c.meta);
  rec.id = curve_id(c);
  rec.analysed = claims.claim(rec.id);
  if (rec.analysed) rec.r = adhesion::analyze_pulloff(c, po);
  rec.tip_radius_m = c.meta.tip_radius_m;
  rec.hamaker_J = c.meta.hamaker_J;
  rec.cutoff_m = c.meta.cutoff_distance_m;
  rec.youngs_modulus_Pa = c.meta.youngs_modulus_Pa;
  rec.poisson_ratio = c.meta.poisson_ratio;
  rec.probe_youngs_modulus_Pa = c.meta.probe_youngs_modulus_Pa;
  rec.probe_poisson_ratio = c.meta.probe_poisson_ratio;
  rec.warnings = c.warnings;
  rec.grid = c.meta.grid;
  return rec;
}

// Per-curve CSV (issue 21): one row per curve with the grid index and stage position of map
// curves and the contact point, in the units a person reads, named in the column
// (pulloff_nN, contact_z_nm), so that a spreadsheet can rebuild the map. Empty cells: not
// known (no grid, no contact, no snap-in).
void print_per_curve_csv(const std::vector<CurveRecord>& curves) {
  fmt::print("file,index,group,grid_ix,grid_iy,position_x_um,position_y_um,ok,flags,population,contact_z_nm,"
             "pulloff_deflection_nm,pulloff_nN,snap_in_nN,adhesion_work_fJ,contact_slope_nm_per_nm\n");
  auto num = [](const std::optional<double>& v, double unit) {
    return v ? fmt::format("{:.9g}", *v / unit) : std::string();
  };
  auto idx = [](const std::optional<std::size_t>& v) { return v ? std::to_string(*v) : std::string(); };
  auto quoted = [](const std::string& t) {  // RFC 4180: a quote inside a field is doubled
    std::string q = "\"";
    for (char ch : t) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  for (const auto& rec : curves) {
    std::string flags;
    for (const auto& f : adhesion::flag_names(rec.r.flags)) flags += (flags.empty() ? "" : ";") + f;
    const GridPosition g = rec.grid.value_or(GridPosition{});
    const auto contact_z = rec.r.contact.found ? std::optional<double>(rec.r.contact.z_m) : std::nullopt;
    fmt::print("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", quoted(rec.file), rec.index, quoted(rec.group),
               idx(g.ix), idx(g.iy), num(g.x_m, 1e-6), num(g.y_m, 1e-6), rec.r.ok() ? 1 : 0, flags,
               rec.population, num(contact_z, 1e-9), num(rec.r.pulloff_deflection_m, 1e-9),
               num(rec.r.pulloff_force_N, 1e-9), num(rec.r.snap_in_force_N, 1e-9), num(rec.r.adhesion_work_J, 1e-15),
               num(rec.r.contact_slope, 1.0));
  }
}

// Many files: workers take whole files (for_each_curve on one file each), results stay
// in input order.
std::vector<FileOutput> run_files(const PulloffCmdOptions& o, const adhesion::PulloffOptions& po,
                                  const std::vector<std::string>& fields, unsigned nthreads,
                                  CurveClaims& claims) {
  const std::size_t nf = o.in.files.size();
  std::vector<FileOutput> out(nf);
  std::atomic<std::size_t> next{0}, curves{0};
  std::size_t done = 0;  // guarded by mu; the main thread waits on cv, never polls
  std::mutex mu;
  std::condition_variable cv;
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= nf) break;
      InputOptions one = o.in;
      one.files = {o.in.files[i]};
      for_each_curve(
          one,
          [&](const std::string& file, std::size_t index, ForceCurve& c) {
            out[i].curves.push_back(make_record(file, index, c, po, fields, claims));
            curves.fetch_add(1);
          },
          out[i].errors);
      std::lock_guard lock(mu);
      ++done;
      cv.notify_one();
    }
  };
  ProgressLine progress("afm pulloff", !o.quiet);
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < nthreads; ++t) pool.emplace_back(worker);
  for (std::unique_lock lock(mu); done < nf;) {
    // Woken by every finished file; the timeout only refreshes the progress line of a
    // long file, it never delays the end of the run.
    cv.wait_for(lock, std::chrono::milliseconds(200));
    progress.update(double(done) / double(nf), fmt::format("{}/{} files, {} curves", done, nf, curves.load()));
  }
  for (auto& t : pool) t.join();
  progress.finish();
  return out;
}

// One file (e.g. a force map): a reader thread parses curves into a bounded queue, this
// thread analyses them in order, so the map never sits whole in memory.
std::vector<FileOutput> run_one_file(const PulloffCmdOptions& o, const adhesion::PulloffOptions& po,
                                     const std::vector<std::string>& fields, CurveClaims& claims) {
  std::vector<FileOutput> out(1);
  struct Item {
    std::string file;
    std::size_t index;
    ForceCurve curve;
  };
  constexpr std::size_t kCapacity = 16;
  std::deque<Item> queue;
  std::mutex mu;
  std::condition_variable cv;
  bool finished = false;
  std::vector<FileError> read_errors;
  std::thread reader([&] {
    for_each_curve(
        o.in,
        [&](const std::string& file, std::size_t index, ForceCurve& c) {
          std::unique_lock lock(mu);
          cv.wait(lock, [&] { return queue.size() < kCapacity; });
          queue.push_back({file, index, std::move(c)});
          cv.notify_all();
        },
        read_errors);
    std::lock_guard lock(mu);
    finished = true;
    cv.notify_all();
  });
  ProgressLine progress("afm pulloff", !o.quiet);
  std::size_t count = 0, map_size = 0;  // map_size: nx ny of a map that states its grid
  while (true) {
    std::optional<Item> item;
    {
      std::unique_lock lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return !queue.empty() || finished; });
      if (!queue.empty()) {
        item = std::move(queue.front());
        queue.pop_front();
        cv.notify_all();
      } else if (finished) {
        break;
      }
    }
    if (item && item->curve.meta.grid && item->curve.meta.grid->nx && item->curve.meta.grid->ny)
      map_size = *item->curve.meta.grid->nx * *item->curve.meta.grid->ny;
    progress.update(map_size > 0 ? double(count) / double(map_size) : 0.0,
                    map_size > 0 ? fmt::format("{}/{} curves", count, map_size) : fmt::format("{} curves", count));
    if (!item) continue;
    try {
      out[0].curves.push_back(make_record(item->file, item->index, item->curve, po, fields, claims));
    } catch (const Error& e) {
      out[0].errors.push_back(
          {item->file + (item->index > 0 ? fmt::format(" (curve {})", item->index) : ""), e.what()});
    }
    ++count;
  }
  reader.join();
  progress.finish();
  out[0].errors.insert(out[0].errors.begin(), read_errors.begin(), read_errors.end());
  return out;
}

// Keeps the first occurrence in input order of each curve identity (moving the analysis
// there when a later occurrence was the one analysed) and returns the dropped ones.
std::vector<Duplicate> drop_duplicates(std::vector<CurveRecord>& curves) {
  std::map<CurveId, std::size_t> first;   // identity -> position of the kept record
  std::map<CurveId, std::size_t> result;  // identity -> position of the analysed record
  std::map<CurveId, std::pair<std::string, std::size_t>> first_name;  // file and index of the first
  for (std::size_t i = 0; i < curves.size(); ++i) {
    if (first.try_emplace(curves[i].id, i).second)
      first_name.emplace(curves[i].id, std::make_pair(curves[i].file, curves[i].index));
    if (curves[i].analysed) result.emplace(curves[i].id, i);
  }
  std::vector<Duplicate> dups;
  std::vector<CurveRecord> kept;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    CurveRecord& rec = curves[i];
    const std::size_t f = first.at(rec.id);
    if (f != i) {
      const auto& [ofile, oindex] = first_name.at(rec.id);
      dups.push_back({rec.file, rec.index, ofile, oindex});
      continue;
    }
    auto it = result.find(rec.id);
    if (it == result.end()) continue;  // the analysis failed; its error is reported once
    if (it->second != i) {
      rec.r = std::move(curves[it->second].r);
      rec.analysed = true;
    }
    kept.push_back(std::move(rec));
  }
  curves = std::move(kept);
  return dups;
}

// The curves of a group that share one spring constant (a cantilever and its calibration).
struct Cantilever {
  std::optional<double> k;
  std::size_t n = 0;
  stats::Summary deflection, force;
};

struct GroupStats {
  std::string key;
  std::vector<std::size_t> members;  ///< positions in the curve list (ok curves)
  std::size_t rejected = 0;
  stats::Summary deflection, force;
  std::optional<double> k_mean, r_mean, hamaker_mean, cutoff_mean;
  stats::MixtureResult mixture;
  std::vector<stats::Summary> population_force;
  std::vector<Cantilever> cantilevers;  ///< by spring constant, in order of appearance
};

// Spring constants are the same when they agree to 1e-6 relative: files state them with
// 5 or more significant digits, so a smaller difference is the same number written twice
// and a larger one a different cantilever or calibration.
bool same_spring_constant(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a || !b) return !a && !b;
  return std::fabs(*a - *b) <= 1e-6 * std::max(std::fabs(*a), std::fabs(*b));
}

std::vector<Cantilever> split_by_spring_constant(const std::vector<std::size_t>& members,
                                                 const std::vector<CurveRecord>& curves,
                                                 stats::Coverage coverage) {
  std::vector<std::optional<double>> ks;
  std::vector<std::vector<double>> d, f;
  for (std::size_t i : members) {
    const auto& r = curves[i].r;
    std::size_t c = 0;
    while (c < ks.size() && !same_spring_constant(ks[c], r.spring_constant_N_per_m)) ++c;
    if (c == ks.size()) {
      ks.push_back(r.spring_constant_N_per_m);
      d.emplace_back();
      f.emplace_back();
    }
    d[c].push_back(*r.pulloff_deflection_m);
    if (r.pulloff_force_N) f[c].push_back(*r.pulloff_force_N);
  }
  std::vector<Cantilever> out;
  for (std::size_t c = 0; c < ks.size(); ++c)
    out.push_back({ks[c], d[c].size(), stats::summarize(d[c], coverage), stats::summarize(f[c], coverage)});
  return out;
}

std::optional<double> mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

int run_pulloff(const PulloffCmdOptions& o) {
  adhesion::PulloffOptions po;
  po.contact.method = adhesion::parse_contact_method(o.contact_method);
  po.baseline.region = baseline::parse_region(o.baseline);
  po.baseline.fraction = o.baseline_fraction;
  po.validate();
  const stats::Coverage coverage = stats::parse_coverage(o.coverage);
  stats::MixtureOptions mo;
  if (o.populations != "auto") {
    std::size_t n = 0;
    try {
      n = static_cast<std::size_t>(std::stoul(o.populations));
    } catch (const std::exception&) {
      throw InvalidArgument("--populations: expected auto or 1..4, found '" + o.populations + "'");
    }
    if (n < 1 || n > 4)
      throw InvalidArgument("--populations: expected auto or 1..4, found '" + o.populations + "'");
    mo.fixed_components = n;
  }
  mo.validate();
  const auto fields = split_group_fields(o.group_by);
  (void)o.in.read_options();  // bad overrides are a usage error before any work

  unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  unsigned nthreads = o.threads > 0 ? o.threads : hw;
  nthreads = static_cast<unsigned>(std::min<std::size_t>(nthreads, o.in.files.size()));
  CurveClaims claims;
  std::vector<FileOutput> per_file = (o.in.files.size() == 1 && (o.threads == 0 ? hw : o.threads) > 1)
                                         ? run_one_file(o, po, fields, claims)
                                         : run_files(o, po, fields, std::max(1u, nthreads), claims);
  std::vector<CurveRecord> curves;
  std::vector<FileError> errors;
  for (auto& f : per_file) {
    for (auto& c : f.curves) curves.push_back(std::move(c));
    for (auto& e : f.errors) errors.push_back(std::move(e));
  }
  const std::vector<Duplicate> duplicates = drop_duplicates(curves);
  // The readers' warnings (e.g. an IBW segment split that follows ZSnsr, not the note),
  // once per analysed curve, as `afm inspect` shows them.
  for (const auto& c : curves)
    for (const auto& w : c.analysed ? c.warnings : std::vector<std::string>{})
      std::cerr << fmt::format("afm: warning: {}{}: {}\n", to_valid_utf8(c.file),
                               c.index > 0 ? fmt::format(" (curve {})", c.index) : "", to_valid_utf8(w));
  for (const auto& w : duplicate_warnings(duplicates)) std::cerr << "afm: warning: " << w << "\n";

  // Groups in order of first appearance.
  std::vector<GroupStats> groups;
  std::map<std::string, std::size_t> gindex;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    auto [it, fresh] = gindex.emplace(curves[i].group, groups.size());
    if (fresh) groups.push_back(GroupStats{curves[i].group, {}, 0, {}, {}, {}, {}, {}, {}, {}, {}, {}});
    GroupStats& g = groups[it->second];
    if (curves[i].r.ok()) g.members.push_back(i);
    else ++g.rejected;
  }
  for (auto& g : groups) {
    std::vector<double> d, f, k, r, h, c;
    for (std::size_t i : g.members) {
      const auto& rec = curves[i];
      d.push_back(*rec.r.pulloff_deflection_m);
      if (rec.r.pulloff_force_N) f.push_back(*rec.r.pulloff_force_N);
      if (rec.r.spring_constant_N_per_m) k.push_back(*rec.r.spring_constant_N_per_m);
      if (rec.tip_radius_m) r.push_back(*rec.tip_radius_m);
      if (rec.hamaker_J) h.push_back(*rec.hamaker_J);
      if (rec.cutoff_m) c.push_back(*rec.cutoff_m);
    }
    g.deflection = stats::summarize(d, coverage);
    g.force = stats::summarize(f, coverage);
    g.cantilevers = split_by_spring_constant(g.members, curves, coverage);
    // A mean over different cantilevers describes none of them.
    g.k_mean = g.cantilevers.size() > 1 ? std::nullopt : mean_of(k);
    g.r_mean = mean_of(r);
    g.hamaker_mean = mean_of(h);
    g.cutoff_mean = mean_of(c);
    g.mixture = stats::detect_populations(d, mo, coverage);
    for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
      std::vector<double> pf;
      for (std::size_t j = 0; j < g.members.size(); ++j) {
        if (g.mixture.membership[j] != p) continue;
        auto& rec = curves[g.members[j]];
        if (g.mixture.components > 1) rec.population = g.mixture.populations[p].label;
        if (rec.r.pulloff_force_N) pf.push_back(*rec.r.pulloff_force_N);
      }
      g.population_force.push_back(stats::summarize(pf, coverage));
    }
  }

  for (const auto& g : groups) {
    if (g.cantilevers.size() < 2) continue;
    std::string ks;
    for (const auto& c : g.cantilevers) ks += (ks.empty() ? "" : ", ") + human(c.k, 1.0, "N/m");
    std::cerr << fmt::format("afm: warning: group '{}' pools curves of {} different spring constants "
                             "({}); the values per spring constant are reported too, "
                             "--group-by spring_constant separates them\n",
                             g.key, g.cantilevers.size(), ks);
  }

  const std::string coverage_name =
      coverage == stats::Coverage::z ? "z = 1.96" : "Student t (n - 1 degrees of freedom)";
  if (o.json) {
    nlohmann::json out;
    nlohmann::json cj = nlohmann::json::array();
    for (const auto& rec : curves) {
      const auto& r = rec.r;
      nlohmann::json j;
      j["file"] = to_valid_utf8(rec.file);
      j["index"] = rec.index;
      j["ok"] = r.ok();
      j["flags"] = adhesion::flag_names(r.flags);
      j["pulloff_deflection_m"] = opt(r.pulloff_deflection_m);
      j["pulloff_force_N"] = opt(r.pulloff_force_N);
      j["snap_in_force_N"] = opt(r.snap_in_force_N);
      j["adhesion_work_J"] = opt(r.adhesion_work_J);
      j["contact_slope"] = opt(r.contact_slope);
      j["group"] = rec.group;
      j["population"] = rec.population.empty() ? nlohmann::json(nullptr) : nlohmann::json(rec.population);
      j["snap_in_deflection_m"] = opt(r.snap_in_deflection_m);
      j["snap_in_distance_m"] = opt(r.snap_in_distance_m);
      j["snap_off_separation_m"] = opt(r.snap_off_separation_m);
      j["contact_index"] = r.contact.found ? nlohmann::json(r.contact.index) : nlohmann::json(nullptr);
      j["contact_z_m"] = r.contact.found ? nlohmann::json(r.contact.z_m) : nlohmann::json(nullptr);
      // Issue 21: a map curve's grid index and stage position, so that a spreadsheet can
      // rebuild the map (null for a single curve).
      const auto* g = rec.grid ? &*rec.grid : nullptr;
      j["grid_ix"] = g && g->ix ? nlohmann::json(*g->ix) : nlohmann::json(nullptr);
      j["grid_iy"] = g && g->iy ? nlohmann::json(*g->iy) : nlohmann::json(nullptr);
      j["position_x_m"] = g && g->x_m ? nlohmann::json(*g->x_m) : nlohmann::json(nullptr);
      j["position_y_m"] = g && g->y_m ? nlohmann::json(*g->y_m) : nlohmann::json(nullptr);
      j["snap_off_index"] = r.snap_off_index ? nlohmann::json(*r.snap_off_index) : nlohmann::json(nullptr);
      j["baseline_noise_m"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.noise_rms)
                                                       : nlohmann::json(nullptr);
      // Issue 15 item 7: how far the retract (approach) baseline is extrapolated past its
      // fit window to the snap-off (contact) point.
      j["baseline_extrapolation_m"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.extrapolation_m)
                                                               : nlohmann::json(nullptr);
      j["approach_baseline_extrapolation_m"] = r.approach_baseline.valid
                                                   ? nlohmann::json(r.approach_baseline.extrapolation_m)
                                                   : nlohmann::json(nullptr);
      // The fit windows (piezo z, m) and models behind those distances.
      auto window = [](const baseline::LineFit& f) {
        return f.valid ? nlohmann::json::array({f.z_lo_m, f.z_hi_m}) : nlohmann::json(nullptr);
      };
      j["baseline_window_m"] = window(r.retract_baseline);
      j["approach_baseline_window_m"] = window(r.approach_baseline);
      j["baseline_tilted"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.tilted) : nlohmann::json(nullptr);
      j["approach_baseline_tilted"] =
          r.approach_baseline.valid ? nlohmann::json(r.approach_baseline.tilted) : nlohmann::json(nullptr);
      j["spring_constant_N_per_m"] = opt(r.spring_constant_N_per_m);
      j["tip_radius_m"] = opt(rec.tip_radius_m);
      j["youngs_modulus_Pa"] = opt(rec.youngs_modulus_Pa);  // sample, from the file
      j["poisson_ratio"] = opt(rec.poisson_ratio);
      j["probe_youngs_modulus_Pa"] = opt(rec.probe_youngs_modulus_Pa);
      j["probe_poisson_ratio"] = opt(rec.probe_poisson_ratio);
      j["notes"] = r.notes;
      j["warnings"] = nlohmann::json::array();  // the reader's warnings for this curve
      for (const auto& w : rec.warnings) j["warnings"].push_back(to_valid_utf8(w));
      cj.push_back(std::move(j));
    }
    out["curves"] = std::move(cj);
    nlohmann::json gj = nlohmann::json::array();
    for (const auto& g : groups) {
      nlohmann::json j;
      j["key"] = g.key;
      j["group_by"] = to_valid_utf8(o.group_by);
      j["n"] = g.deflection.n;
      j["rejected"] = g.rejected;
      j.update(summary_json(g.deflection, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
      j["n_force"] = g.force.n;
      j.update(summary_json(g.force, "mean_force_N", "std_force_N", "ci95_force_N"));
      j["coverage"] = stats::to_string(coverage);
      j["coverage_description"] = coverage_name;
      j["coverage_factor"] = g.deflection.n > 1 ? nlohmann::json(g.deflection.factor) : nlohmann::json(nullptr);
      j["spring_constant_N_per_m"] = opt(g.k_mean);  // null when the group mixes spring constants
      nlohmann::json kj = nlohmann::json::array();
      for (const auto& c : g.cantilevers) {
        nlohmann::json q;
        q["spring_constant_N_per_m"] = opt(c.k);
        q["n"] = c.n;
        q.update(summary_json(c.deflection, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
        q["n_force"] = c.force.n;
        q.update(summary_json(c.force, "mean_force_N", "std_force_N", "ci95_force_N"));
        kj.push_back(std::move(q));
      }
      j["spring_constants"] = std::move(kj);
      j["mixed_spring_constants"] = g.cantilevers.size() > 1;
      j["tip_radius_m"] = opt(g.r_mean);
      if (g.hamaker_mean) j["hamaker_J"] = *g.hamaker_mean;
      if (g.cutoff_mean) j["cutoff_distance_m"] = *g.cutoff_mean;
      j["populations_reason"] = g.mixture.reason;
      nlohmann::json bic = nlohmann::json::array();
      for (double b : g.mixture.bic) bic.push_back(std::isfinite(b) ? nlohmann::json(b) : nlohmann::json(nullptr));
      j["bic"] = bic;
      nlohmann::json pj = nlohmann::json::array();
      for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
        const auto& pop = g.mixture.populations[p];
        nlohmann::json q;
        q["label"] = pop.label;
        q["n"] = pop.summary.n;
        q.update(summary_json(pop.summary, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
        q.update(summary_json(g.population_force[p], "mean_force_N", "std_force_N", "ci95_force_N"));
        q["weight"] = pop.weight;
        nlohmann::json mem = nlohmann::json::array();
        for (std::size_t j2 = 0; j2 < g.members.size(); ++j2)
          if (g.mixture.membership[j2] == p) mem.push_back(g.members[j2]);
        q["curves"] = mem;  // positions in "curves"
        pj.push_back(std::move(q));
      }
      j["populations"] = std::move(pj);
      gj.push_back(std::move(j));
    }
    out["groups"] = std::move(gj);
    out["errors"] = errors_json(errors);
    nlohmann::json dj = nlohmann::json::array();
    for (const auto& d : duplicates)
      dj.push_back({{"file", to_valid_utf8(d.file)}, {"index", d.index}, {"same_as_file", to_valid_utf8(d.same_as_file)},
                    {"same_as_index", d.same_as_index}});
    out["duplicates"] = std::move(dj);  // dropped curves (each the same as a kept one)
    out["options"] = {{"contact_method", adhesion::to_string(po.contact.method)},
                      {"baseline", baseline::to_string(po.baseline.region)},
                      {"baseline_fraction", po.baseline.fraction},
                      {"group_by", to_valid_utf8(o.group_by)},
                      {"coverage", stats::to_string(coverage)},
                      {"populations", o.populations}};
    std::cout << out.dump(2) << "\n";
  } else if (o.csv && o.per_curve) {
    print_per_curve_csv(curves);
  } else if (o.csv) {
    fmt::print("key,population,n,rejected,mean_deflection_m,std_deflection_m,ci95_deflection_m,"
               "mean_force_N,std_force_N,ci95_force_N,coverage,spring_constant_N_per_m,tip_radius_m\n");
    auto num = [](double v, bool have) { return have ? fmt::format("{:.9g}", v) : std::string(); };
    for (const auto& g : groups) {
      auto row = [&](const std::string& pop, const stats::Summary& d, const stats::Summary& f,
                     std::size_t rejected) {
        fmt::print("\"{}\",{},{},{},{},{},{},{},{},{},{},{},{}\n", g.key, pop, d.n, rejected,
                   num(d.mean, d.n > 0), num(d.sd, d.n > 1), num(d.ci95, d.n > 1), num(f.mean, f.n > 0),
                   num(f.sd, f.n > 1), num(f.ci95, f.n > 1), stats::to_string(coverage),
                   g.k_mean ? fmt::format("{:.9g}", *g.k_mean) : "", g.r_mean ? fmt::format("{:.9g}", *g.r_mean) : "");
      };
      row("all", g.deflection, g.force, g.rejected);
      if (g.mixture.components > 1)
        for (std::size_t p = 0; p < g.mixture.populations.size(); ++p)
          row(g.mixture.populations[p].label, g.mixture.populations[p].summary, g.population_force[p], 0);
    }
  } else {
    fmt::print("pull-off by {} ({} curves, 95 % interval of the mean: {})\n", o.group_by, curves.size(),
               coverage_name);
    for (const auto& g : groups) {
      fmt::print("\n{}: n = {}{}\n", g.key, g.deflection.n,
                 g.rejected > 0 ? fmt::format(" ({} rejected)", g.rejected) : "");
      if (g.deflection.n == 0) continue;
      // One curve has no spread: its SD and interval are undefined, not zero (the JSON and
      // CSV leave them null/empty too).
      auto spread = [](const auto& s, double unit, const char* u) {
        return s.n > 1 ? fmt::format("SD {:.2f} {}, 95 % interval +- {:.2f} {}", s.sd / unit, u, s.ci95 / unit, u)
                       : std::string("no SD or interval from one curve");
      };
      fmt::print("  pull-off deflection: mean {:.2f} nm, {}\n", g.deflection.mean / units::nm,
                 spread(g.deflection, units::nm, "nm"));
      if (g.force.n > 0)
        fmt::print("  pull-off force:      mean {:.2f} nN, {}\n", g.force.mean / units::nN,
                   spread(g.force, units::nN, "nN"));
      if (g.cantilevers.size() > 1) {
        fmt::print("  {} different spring constants pooled (warning); per spring constant:\n",
                   g.cantilevers.size());
        for (const auto& c : g.cantilevers) {
          fmt::print("    k {}: n = {}, pull-off deflection mean {:.2f} nm", human(c.k, 1.0, "N/m"), c.n,
                     c.deflection.mean / units::nm);
          if (c.force.n > 0) fmt::print(", force mean {:.2f} nN", c.force.mean / units::nN);
          if (c.deflection.n > 1) fmt::print(" (95 % +- {:.2f} nm)", c.deflection.ci95 / units::nm);
          fmt::print("\n");
        }
        fmt::print("  tip radius {}\n", human(g.r_mean, units::nm, "nm"));
      } else {
        fmt::print("  spring constant {}, tip radius {}\n", human(g.k_mean, 1.0, "N/m"),
                   human(g.r_mean, units::nm, "nm"));
      }
      fmt::print("  populations: {} ({})\n", g.mixture.components, g.mixture.reason);
      if (g.mixture.components > 1) {
        for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
          const auto& s = g.mixture.populations[p].summary;
          const auto& f = g.population_force[p];
          fmt::print("    {}: n = {}, mean {:.2f} nm, SD {:.2f} nm, 95 % +- {:.2f} nm; force {:.2f} +- {:.2f} nN\n",
                     g.mixture.populations[p].label, s.n, s.mean / units::nm, s.sd / units::nm,
                     s.ci95 / units::nm, f.mean / units::nN, f.ci95 / units::nN);
        }
      }
    }
    std::size_t nrej = 0;
    for (const auto& rec : curves) nrej += rec.r.ok() ? 0 : 1;
    if (nrej > 0) {
      fmt::print("\nrejected curves ({}):\n", nrej);
      for (const auto& rec : curves) {
        if (rec.r.ok()) continue;
        std::string flags;
        for (const auto& f : adhesion::flag_names(rec.r.flags)) flags += (flags.empty() ? "" : ", ") + f;
        fmt::print("  {} (curve {}): {}\n", rec.file, rec.index, flags);
      }
    }
  }
  report_errors(errors);
  return batch_exit_code(curves.size(), errors);
}

}  // namespace

void setup_pulloff(CLI::App& app) {
  auto opts = std::make_shared<PulloffCmdOptions>();
  auto* sub = app.add_subcommand(
      "pulloff",
      "Pull-off deflection and force per curve (baseline, contact point, snap-off, snap-in, "
      "adhesion work, quality flags), per-group mean with a 95 % interval and populations");
  add_input_options(sub, opts->in);
  sub->add_option("--group-by", opts->group_by,
                  "Group curves by sample, probe, environment, file, or any metadata key of the "
                  "file (comma-separated for several, e.g. sample,environment)")
      ->capture_default_str();
  sub->add_flag("--json", opts->json, "JSON output (keys in docs/adhesion.md)");
  sub->add_flag("--csv", opts->csv, "CSV output: one row per group and population");
  sub->add_flag("--per-curve", opts->per_curve, "With --csv: one row per curve instead");
  sub->add_option("--coverage", opts->coverage,
                  "95 % interval of the mean: t (Student t, n-1 dof) or z (1.96)")
      ->capture_default_str();
  sub->add_option("--populations", opts->populations,
                  "Populations per group: auto (Gaussian mixture 1..4 by BIC) or a fixed number; "
                  "1 disables detection")
      ->capture_default_str();
  sub->add_option("--contact-method", opts->contact_method,
                  "Contact point: rov (ratio of variances, Gavara 2016) or piecewise (constant + line fit)")
      ->capture_default_str();
  sub->add_option("--baseline", opts->baseline,
                  "Baseline region: auto (far part of the non-contact range) or fixed (farthest "
                  "30 % of each segment's z range)")
      ->capture_default_str();
  sub->add_option("--baseline-fraction", opts->baseline_fraction,
                  "auto baseline, retract: the shortest far window, as a fraction of the non-contact z "
                  "range from the far end (docs/adhesion.md)")
      ->capture_default_str();
  sub->add_option("--threads", opts->threads, "Worker threads (default: all cores)");
  sub->add_flag("--quiet,-q", opts->quiet, "No progress bar");
  set_action(sub, [opts] { return run_pulloff(*opts); });
}

}  // namespace afm::cli
