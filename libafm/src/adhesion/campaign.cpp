#include "afm/campaign.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/utf8.hpp"

namespace afm::adhesion {

std::string group_key(const std::vector<std::string>& fields, const std::string& file, const Metadata& m) {
  std::string key;
  for (const auto& f : fields) {
    std::string v;
    if (f == "sample") v = m.sample;
    else if (f == "probe") v = m.probe;
    else if (f == "environment") v = m.environment;
    else if (f == "file") v = to_valid_utf8(file);
    else if (f == "spring_constant") {
      if (m.spring_constant_N_per_m) v = fmt::format("{:.6g} N/m", *m.spring_constant_N_per_m);
    }
    else if (auto it = m.extra.find(f); it != m.extra.end()) v = it->second;
    if (v.empty()) v = "(none)";
    key += (key.empty() ? "" : "/") + v;
  }
  return key;
}

namespace {

// The record of a curve without its analysis.
CurveResult describe_curve(const ForceCurve& c, const std::string& file, std::size_t index, const CampaignOptions& o) {
  CurveResult rec;
  rec.file = file;
  rec.index = index;
  rec.group = group_key(o.group_by, file, c.meta);
  rec.id = curve_id(c);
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

}  // namespace

CurveResult analyze_curve(const ForceCurve& curve, const std::string& file, std::size_t index,
                          const CampaignOptions& options) {
  CurveResult rec = describe_curve(curve, file, index, options);
  rec.r = analyze_pulloff(curve, options.pulloff);
  return rec;
}

void CampaignOptions::validate() const {
  pulloff.validate();
  mixture.validate();
  if (group_by.empty()) throw InvalidArgument("group_by: give sample, probe, environment, file or a key");
  for (const auto& f : group_by)
    if (f.empty()) throw InvalidArgument("group_by: empty field");
}

namespace {

// A curve another file (or an earlier curve) already brought is not analysed again:
// summarize_campaign() keeps its first occurrence in input order.
CurveResult make_record(const std::string& file, std::size_t index, const ForceCurve& c, const CampaignOptions& o,
                        CurveClaims& claims) {
  CurveResult rec = describe_curve(c, file, index, o);
  rec.analysed = claims.claim(rec.id);
  if (rec.analysed) rec.r = analyze_pulloff(c, o.pulloff);
  return rec;
}

struct FileOutput {
  std::vector<CurveResult> curves;
  std::vector<io::FileError> errors;
};

// The description is formatted only when someone listens: a library caller without a
// progress callback pays nothing per curve.
template <typename Detail>
void report(const CampaignOptions& o, double fraction, Detail&& detail) {
  if (o.progress) o.progress(fraction, detail());
}

// Many files: workers take whole files, results stay in input order.
std::vector<FileOutput> run_files(const std::vector<std::string>& files, const CampaignOptions& o,
                                  unsigned nthreads, CurveClaims& claims) {
  const std::size_t nf = files.size();
  std::vector<FileOutput> out(nf);
  std::atomic<std::size_t> next{0}, curves{0};
  std::size_t done = 0;  // guarded by mu; the calling thread waits on cv, never polls
  std::mutex mu;
  std::condition_variable cv;
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= nf) break;
      io::for_each_curve(
          {files[i]}, o.read,
          [&](const std::string& file, std::size_t index, ForceCurve& c) {
            out[i].curves.push_back(make_record(file, index, c, o, claims));
            curves.fetch_add(1);
          },
          out[i].errors);
      std::lock_guard lock(mu);
      ++done;
      cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < nthreads; ++t) pool.emplace_back(worker);
  for (std::unique_lock lock(mu); done < nf;) {
    // Woken by every finished file; the timeout only refreshes the progress of a long
    // file, it never delays the end of the run.
    cv.wait_for(lock, std::chrono::milliseconds(200));
    report(o, double(done) / double(nf), [&] { return fmt::format("{}/{} files, {} curves", done, nf, curves.load()); });
  }
  for (auto& t : pool) t.join();
  return out;
}

// One file (e.g. a force map): a reader thread parses curves into a bounded queue, the
// calling thread analyses them in order, so the map never sits whole in memory.
std::vector<FileOutput> run_one_file(const std::string& path, const CampaignOptions& o, CurveClaims& claims) {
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
  std::vector<io::FileError> read_errors;
  std::thread reader([&] {
    io::for_each_curve(
        {path}, o.read,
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
    report(o, map_size > 0 ? double(count) / double(map_size) : 0.0, [&] {
      return map_size > 0 ? fmt::format("{}/{} curves", count, map_size) : fmt::format("{} curves", count);
    });
    if (!item) continue;
    try {
      out[0].curves.push_back(make_record(item->file, item->index, item->curve, o, claims));
    } catch (const Error& e) {
      out[0].errors.push_back(
          {item->file + (item->index > 0 ? fmt::format(" (curve {})", item->index) : ""), e.what()});
    }
    ++count;
  }
  reader.join();
  out[0].errors.insert(out[0].errors.begin(), read_errors.begin(), read_errors.end());
  return out;
}

// Keeps the first occurrence in input order of each curve identity (moving the analysis
// there when a later occurrence was the one analysed) and returns the dropped ones.
std::vector<Duplicate> drop_duplicates(std::vector<CurveResult>& curves) {
  std::map<CurveId, std::size_t> first;   // identity -> position of the kept record
  std::map<CurveId, std::size_t> result;  // identity -> position of the analysed record
  std::map<CurveId, std::pair<std::string, std::size_t>> first_name;  // file and index of the first
  for (std::size_t i = 0; i < curves.size(); ++i) {
    if (first.try_emplace(curves[i].id, i).second)
      first_name.emplace(curves[i].id, std::make_pair(curves[i].file, curves[i].index));
    if (curves[i].analysed) result.emplace(curves[i].id, i);
  }
  std::vector<Duplicate> dups;
  std::vector<CurveResult> kept;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    CurveResult& rec = curves[i];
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

// Spring constants are the same when they agree to 1e-6 relative: files state them with
// 5 or more significant digits, so a smaller difference is the same number written twice
// and a larger one a different cantilever or calibration.
bool same_spring_constant(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a || !b) return !a && !b;
  return std::fabs(*a - *b) <= 1e-6 * std::max(std::fabs(*a), std::fabs(*b));
}

std::vector<Cantilever> split_by_spring_constant(const std::vector<std::size_t>& members,
                                                 const std::vector<CurveResult>& curves,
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

// Groups in order of first appearance; ok curves are members, the others rejected.
std::vector<GroupResult> form_groups(const std::vector<CurveResult>& curves) {
  std::vector<GroupResult> groups;
  std::map<std::string, std::size_t> gindex;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    auto [it, fresh] = gindex.emplace(curves[i].group, groups.size());
    if (fresh) {
      groups.emplace_back();
      groups.back().key = curves[i].group;
    }
    GroupResult& g = groups[it->second];
    if (curves[i].r.ok()) g.members.push_back(i);
    else ++g.rejected;
  }
  return groups;
}

// Statistics, cantilevers and populations of one group; labels the member curves with
// their population when there are two or more.
void summarize_group(GroupResult& g, std::vector<CurveResult>& curves, const CampaignOptions& o) {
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
  g.deflection = stats::summarize(d, o.coverage);
  g.force = stats::summarize(f, o.coverage);
  g.cantilevers = split_by_spring_constant(g.members, curves, o.coverage);
  g.k_mean = g.cantilevers.size() > 1 ? std::nullopt : mean_of(k);
  g.r_mean = mean_of(r);
  g.hamaker_mean = mean_of(h);
  g.cutoff_mean = mean_of(c);
  g.mixture = stats::detect_populations(d, o.mixture, o.coverage);
  for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
    std::vector<double> pf;
    for (std::size_t j = 0; j < g.members.size(); ++j) {
      if (g.mixture.membership[j] != p) continue;
      auto& rec = curves[g.members[j]];
      if (g.mixture.components > 1) rec.population = g.mixture.populations[p].label;
      if (rec.r.pulloff_force_N) pf.push_back(*rec.r.pulloff_force_N);
    }
    g.population_force.push_back(stats::summarize(pf, o.coverage));
  }
}

}  // namespace

std::vector<CurveResult> analyze_files(const std::vector<std::string>& files, const CampaignOptions& options,
                                       CurveClaims& claims, std::vector<io::FileError>& errors) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned wanted = options.threads > 0 ? options.threads : hw;
  std::vector<FileOutput> per_file =
      (files.size() == 1 && wanted > 1)
          ? run_one_file(files.front(), options, claims)
          : run_files(files, options,
                      std::max(1u, static_cast<unsigned>(std::min<std::size_t>(wanted, files.size()))), claims);
  std::vector<CurveResult> curves;
  for (auto& f : per_file) {
    for (auto& c : f.curves) curves.push_back(std::move(c));
    for (auto& e : f.errors) errors.push_back(std::move(e));
  }
  return curves;
}

Campaign summarize_campaign(std::vector<CurveResult> curves, std::vector<io::FileError> errors,
                            const CampaignOptions& options) {
  Campaign out;
  out.duplicates = drop_duplicates(curves);
  out.curves = std::move(curves);
  out.errors = std::move(errors);
  out.groups = form_groups(out.curves);
  for (auto& g : out.groups) summarize_group(g, out.curves, options);
  return out;
}

Campaign analyze_campaign(const std::vector<std::string>& files, const CampaignOptions& options) {
  options.validate();
  CurveClaims claims;
  std::vector<io::FileError> errors;
  std::vector<CurveResult> curves = analyze_files(files, options, claims, errors);
  return summarize_campaign(std::move(curves), std::move(errors), options);
}

}  // namespace afm::adhesion
