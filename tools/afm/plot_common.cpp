#include "plot_common.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "pulloff_json.hpp"

namespace afm::cli {

namespace {

// The curves of an `afm pulloff --json` result (keys in docs/adhesion.md).
void read_pulloff_json(const std::string& path, PulloffPass& out, std::map<std::string, std::size_t>& at,
                       std::vector<std::vector<std::optional<double>>>& forces) {
  const nlohmann::json j = read_json_file(path, "the result file", "");
  auto curves = j.find("curves");
  if (curves == j.end() || !curves->is_array()) {
    FileLocation w;
    w.entry = "curves";
    throw ParseError(path, w, "expected an `afm pulloff --json` result with a curves array, found none");
  }
  std::size_t i = 0;
  for (const auto& c : *curves) {
    const std::string where = fmt::format("curves[{}]", i++);
    auto need = [&](const char* key) -> const nlohmann::json& {
      auto it = c.find(key);
      if (it == c.end()) {
        FileLocation w;
        w.entry = where + "." + key;
        throw ParseError(path, w, "expected the key, found none");
      }
      return *it;
    };
    const std::string group = need("group").is_string() ? need("group").get<std::string>() : std::string("(none)");
    auto [it, fresh] = at.emplace(group, out.groups.size());
    if (fresh) {
      out.groups.push_back({group, {}, {}, 0});
      forces.emplace_back();
    }
    ++out.curves;
    auto& g = out.groups[it->second];
    const auto& d = need("pulloff_deflection_m");
    if (!need("ok").is_boolean() || !need("ok").get<bool>() || !d.is_number()) {
      ++g.rejected;
      continue;
    }
    g.deflection_m.push_back(d.get<double>());
    const auto& fo = need("pulloff_force_N");
    forces[it->second].push_back(fo.is_number() ? std::optional<double>(fo.get<double>()) : std::nullopt);
  }
}

}  // namespace

std::string display_group(const std::string& key, const std::vector<std::string>& fields) {
  // group_key joins the fields with '/' and writes "(none)" for a field a curve lacks.
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::size_t end = i + 1 < fields.size() ? key.find('/', start) : std::string::npos;
    parts.push_back(key.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (parts.size() != fields.size()) return key;  // a value holding '/': as it is
  std::string missing, shown;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i] == "(none)") missing += (missing.empty() ? "" : ", ") + fields[i];
    else shown += (shown.empty() ? "" : "/") + parts[i];
  }
  if (missing.empty()) return key;
  return (shown.empty() ? std::string("all curves") : shown) + " (no " + missing + " in the files)";
}

PulloffPass collect_pulloffs(const InputOptions& in, const std::string& group_by,
                             const adhesion::PulloffOptions& po, std::optional<figures::MapQuantity> map_quantity,
                             const CurveVisitor& on_curve) {
  const auto fields = split_group_fields(group_by);
  PulloffPass out;
  std::map<std::string, std::size_t> at;
  std::vector<std::vector<std::optional<double>>> forces;
  std::optional<figures::ForceMapBuilder> map;
  if (map_quantity) map.emplace(*map_quantity, po);
  InputOptions curves_in = in;
  curves_in.files.clear();
  for (const auto& f : in.files) {
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".json") == 0) {
      try {
        read_pulloff_json(f, out, at, forces);
        out.inputs.push_back(f);
      } catch (const Error& e) {
        out.errors.push_back({f, e.what()});
      }
    } else {
      curves_in.files.push_back(f);
    }
  }
  std::string last_file;
  FirstOccurrences first;
  if (!curves_in.files.empty()) {
    for_each_curve(
        curves_in,
        [&](const std::string& file, std::size_t index, ForceCurve& c) {
          if (file != last_file) {
            out.inputs.push_back(file);
            last_file = file;
          }
          if (auto dup = first.seen(c, file, index)) {
            out.duplicates.push_back(std::move(*dup));
            return;
          }
          ++out.curves;
          const std::string key = group_key(fields, file, c.meta);
          auto [it, fresh] = at.emplace(key, out.groups.size());
          if (fresh) {
            out.groups.push_back({key, {}, {}, 0});
            forces.emplace_back();
          }
          auto& g = out.groups[it->second];
          std::optional<adhesion::PulloffResult> r;
          try {
            r = adhesion::analyze_pulloff(c, po);
            if (r->ok()) {
              g.deflection_m.push_back(*r->pulloff_deflection_m);
              forces[it->second].push_back(r->pulloff_force_N);
            } else {
              ++g.rejected;
            }
          } catch (const MissingMetadata&) {
            ++g.rejected;
          }
          if (c.meta.grid) {
            ++out.with_grid;
            if (map) map->add(c);
          }
          if (on_curve) on_curve(file, index, c, r ? &*r : nullptr);
        },
        out.errors);
  }
  for (std::size_t i = 0; i < out.groups.size(); ++i) {
    const auto& f = forces[i];
    const bool all = !f.empty() && std::all_of(f.begin(), f.end(), [](const auto& v) { return v.has_value(); });
    if (all)
      for (const auto& v : f) out.groups[i].force_N.push_back(*v);
  }
  for (auto& g : out.groups) g.key = display_group(g.key, fields);
  if (map && out.with_grid > 0) out.map = std::move(map);
  for (const auto& w : duplicate_warnings(out.duplicates)) std::cerr << "afm: warning: " << w << "\n";
  return out;
}

ThesisRun run_thesis(const std::string& data_dir, const std::string& campaign_pulloff,
                     const thesis::ReproduceOptions& ro) {
  std::vector<std::string> tried;
  const auto dir = find_thesis_data_dir(data_dir, tried);
  if (dir.empty()) {
    std::string t;
    for (const auto& s : tried) t += (t.empty() ? "" : ", ") + s;
    throw InvalidArgument("reproduce thesis: data/thesis/ not found (tried " + t + "); give --data DIR");
  }
  ThesisRun run{dir, thesis::load(dir), {}, std::nullopt, {}};
  run.report = thesis::reproduce(run.data, ro);
  if (!campaign_pulloff.empty()) {
    const auto groups = read_pulloff_result(campaign_pulloff);
    const auto rows = thesis::with_pulloff_groups(run.data.inputs, groups, "air", &run.unmatched);
    run.campaign = thesis::reproduce_from_inputs(run.data, rows, ro, "pull-off result " + campaign_pulloff, false);
  }
  return run;
}

plot::RenderOptions FigureSize::resolve(int dw, int dh) const {
  plot::RenderOptions r{dw, dh, 1.0};
  if (width > 0 && height > 0) {
    r = {width, height, std::min(static_cast<double>(width) / dw, static_cast<double>(height) / dh)};
  } else if (width > 0) {
    r = {width, static_cast<int>(std::lround(static_cast<double>(dh) * width / dw)), static_cast<double>(width) / dw};
  } else if (height > 0) {
    r = {static_cast<int>(std::lround(static_cast<double>(dw) * height / dh)), height, static_cast<double>(height) / dh};
  }
  return r;
}

void add_size_options(CLI::App* sub, FigureSize& size) {
  sub->add_option("--width", size.width, "Width in pixels (fonts scale with it; the height keeps the aspect ratio)");
  sub->add_option("--height", size.height, "Height in pixels (fonts scale with it)");
}

CLI::Option* add_figure_output(CLI::App* sub, std::string& output, const std::string& name,
                               const std::string& what) {
  const CLI::Validator suffix(
      [](std::string& v) -> std::string {
        std::string ext = std::filesystem::path(v).extension().string();
        for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (ext == ".svg" || ext == ".png" || ext == ".pdf" || ext == ".eps") return {};
        return "'" + v + "': expected a .svg, .png, .pdf or .eps file name";
      },
      "FIGURE");
  return sub->add_option(name, output, what + " (.svg, .png, .pdf or .eps)")->check(suffix);
}

}  // namespace afm::cli
