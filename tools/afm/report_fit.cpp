#include "report_fit.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/fit.hpp"

namespace afm::cli {

namespace {

/// One curve entry of an afm fit result (keys in docs/contact.md).
struct FitRow {
  std::string file;
  std::size_t index = 0;
  std::string group, model, regime;
  bool converged = false;
  double estar = 0.0, estar_u = 0.0, e = 0.0, e_u = 0.0;
  std::optional<double> w, w_u, chi2, tabor;
  std::optional<GridPosition> grid;
};

/// Reads the fields of curves[i]; ParseError naming curves[i].KEY otherwise.
class Entry {
 public:
  Entry(const std::string& path, const nlohmann::json& c, std::size_t i)
      : path_(path), c_(c), where_(fmt::format("curves[{}]", i)) {}
  const nlohmann::json& need(const char* key) const {
    auto it = c_.find(key);
    if (it == c_.end()) fail(key, "expected the key of afm fit --json, found none");
    return *it;
  }
  double number(const char* key) const {
    const auto& v = need(key);
    if (!v.is_number()) fail(key, "expected a number, found " + v.dump());
    return v.get<double>();
  }
  /// A number or null (absent counts as null: older results lack some keys).
  std::optional<double> maybe(const char* key) const {
    auto it = c_.find(key);
    if (it == c_.end() || it->is_null()) return std::nullopt;
    if (!it->is_number()) fail(key, "expected a number or null, found " + it->dump());
    return it->get<double>();
  }
  std::string text(const char* key, const std::string& fallback) const {
    auto it = c_.find(key);
    return it != c_.end() && it->is_string() ? it->get<std::string>() : fallback;
  }
  std::optional<std::size_t> count(const nlohmann::json& g, const char* key) const {
    auto it = g.find(key);
    if (it == g.end() || it->is_null()) return std::nullopt;
    if (!it->is_number_unsigned()) fail(std::string("grid.") + key, "expected an index >= 0, found " + it->dump());
    return it->get<std::size_t>();
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    FileLocation w;
    w.entry = where_ + "." + key;
    throw ParseError(path_, w, what);
  }

 private:
  const std::string& path_;
  const nlohmann::json& c_;
  std::string where_;
};

std::optional<GridPosition> read_grid(const Entry& e, const nlohmann::json& c) {
  auto it = c.find("grid");
  if (it == c.end() || it->is_null()) return std::nullopt;
  if (!it->is_object()) e.fail("grid", "expected an object or null, found " + it->dump());
  GridPosition g;
  g.index = e.count(*it, "index").value_or(0);
  g.ix = e.count(*it, "ix");
  g.iy = e.count(*it, "iy");
  g.nx = e.count(*it, "nx");
  g.ny = e.count(*it, "ny");
  for (auto [key, dst] : {std::pair{"x_m", &g.x_m}, std::pair{"y_m", &g.y_m}}) {
    auto v = it->find(key);
    if (v != it->end() && v->is_number()) *dst = v->get<double>();
  }
  return g;
}

FitRow read_row(const std::string& path, const nlohmann::json& c, std::size_t i) {
  const Entry e(path, c, i);
  if (!c.is_object()) e.fail("", "expected an object, found " + c.dump());
  FitRow r;
  r.file = e.text("file", path);
  r.index = static_cast<std::size_t>(e.maybe("index").value_or(static_cast<double>(i)));
  r.group = e.text("group", "-");
  r.model = e.text("model", "?");
  r.regime = e.text("regime", "");
  const auto& conv = e.need("converged");
  if (!conv.is_boolean()) e.fail("converged", "expected true or false, found " + conv.dump());
  r.converged = conv.get<bool>();
  r.estar = e.number("reduced_modulus_Pa");
  r.estar_u = e.number("reduced_modulus_Pa_u95");
  r.e = e.number("youngs_modulus_Pa");
  r.e_u = e.number("youngs_modulus_Pa_u95");
  r.w = e.maybe("work_of_adhesion_J_per_m2");
  r.w_u = e.maybe("work_of_adhesion_J_per_m2_u95");
  r.chi2 = e.maybe("chi2_per_ndf");
  r.tabor = e.maybe("tabor_parameter");
  r.grid = read_grid(e, c);
  return r;
}

/// The unit of a modulus column: Pa, kPa, MPa or GPa by the largest value.
struct Scale {
  double unit = 1.0;
  const char* name = "Pa";
};
Scale modulus_scale(const std::vector<FitRow>& rows) {
  double m = 0.0;
  for (const auto& r : rows) m = std::max({m, std::abs(r.estar), std::abs(r.e)});
  if (m >= 1e9) return {1e9, "GPa"};
  if (m >= 1e6) return {1e6, "MPa"};
  if (m >= 1e3) return {1e3, "kPa"};
  return {1.0, "Pa"};
}

std::string pm(double v, std::optional<double> u, double unit) {
  if (!u) return fmt::format("{:.4g}", v / unit);
  return fmt::format("{:.4g} +- {:.2g}", v / unit, *u / unit);
}
std::string maybe_num(const std::optional<double>& v) { return v ? fmt::format("{:.3g}", *v) : std::string("-"); }
std::optional<double> num_of(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  return it != j.end() && it->is_number() ? std::optional<double>(it->get<double>()) : std::nullopt;
}

constexpr double kWorkUnit = 1e-3;  // mJ/m^2

report::Table curve_table(const std::vector<FitRow>& rows, const Scale& s, std::size_t max_rows) {
  report::Table t;
  t.caption = "Fitted curves (value +- the half-width of its 95 % interval)";
  t.header = {"file", "curve", "group", "model", "converged", fmt::format("E* ({})", s.name),
              fmt::format("E ({})", s.name), "W (mJ/m^2)", "chi^2/ndf", "Tabor", "regime"};
  for (std::size_t i = 0; i < rows.size() && i < max_rows; ++i) {
    const FitRow& r = rows[i];
    t.rows.push_back({r.file, std::to_string(r.index), r.group, r.model, r.converged ? "yes" : "NO",
                      pm(r.estar, r.estar_u, s.unit), pm(r.e, r.e_u, s.unit),
                      r.w ? pm(*r.w, r.w_u, kWorkUnit) : std::string("-"), maybe_num(r.chi2), maybe_num(r.tabor),
                      r.regime.empty() ? std::string("-") : r.regime});
  }
  return t;
}

report::Table group_table(const nlohmann::json& groups, const Scale& s) {
  report::Table t;
  t.caption = "Group means (converged curves; +- the 95 % interval of the mean, as afm fit)";
  t.header = {"group", "n", fmt::format("mean E* ({})", s.name), fmt::format("mean E ({})", s.name), "n (W)",
              "mean W (mJ/m^2)", "Tabor (from the means)", "regime"};
  auto mean = [](const nlohmann::json& g, const char* m, const char* ci, double unit) {
    const auto v = num_of(g, m);
    return v ? pm(*v, num_of(g, ci), unit) : std::string("-");
  };
  for (const auto& g : groups) {
    if (!g.is_object()) continue;
    t.rows.push_back({g.value("key", std::string("-")), g.contains("n") ? g["n"].dump() : "-",
                      mean(g, "mean_reduced_modulus_Pa", "ci95_reduced_modulus_Pa", s.unit),
                      mean(g, "mean_youngs_modulus_Pa", "ci95_youngs_modulus_Pa", s.unit),
                      g.contains("n_work") ? g["n_work"].dump() : "-",
                      mean(g, "mean_work_of_adhesion_J_per_m2", "ci95_work_of_adhesion_J_per_m2", kWorkUnit),
                      maybe_num(num_of(g, "tabor_parameter")),
                      g.contains("regime") && g["regime"].is_string() ? g["regime"].get<std::string>() : "-"});
  }
  return t;
}

/// The map of E (or W) over the curves with grid positions; nullopt with fewer than two.
std::optional<figures::ForceMapBuilder> fit_map(const std::vector<FitRow>& rows, figures::MapQuantity q,
                                                const std::string& path) {
  const auto n = std::count_if(rows.begin(), rows.end(), [](const FitRow& r) { return r.grid.has_value(); });
  if (n < 2) return std::nullopt;
  figures::ForceMapBuilder map(q);
  fit::Options fo;
  try {
    fo.model = fit::parse_model(rows.front().model);
  } catch (const Error&) {
  }
  map.set_fit_options(fo);
  for (const auto& r : rows) {
    if (!r.grid) continue;
    std::optional<double> v;
    std::string reason = r.converged ? "" : "fit_not_converged";
    if (r.converged) v = q == figures::MapQuantity::modulus ? std::optional<double>(r.e) : r.w;
    if (r.converged && !v) reason = "no_work_of_adhesion (fit dmt, jkr or md)";
    map.add_value(*r.grid, v, reason, path);
  }
  return map;
}

void maps(report::Document& doc, const std::vector<FitRow>& rows, const std::string& path) {
  const bool any_w = std::any_of(rows.begin(), rows.end(), [](const FitRow& r) { return r.w.has_value(); });
  for (auto q : {figures::MapQuantity::modulus, figures::MapQuantity::work_of_adhesion}) {
    if (q == figures::MapQuantity::work_of_adhesion && !any_w) continue;
    try {
      const auto map = fit_map(rows, q, path);
      if (!map) return;
      const std::string note = map->note();
      doc.figure(map->heat_map(),
                 fmt::format("{} map of {}: {} x {} cells from {} fitted curves.{}",
                             q == figures::MapQuantity::modulus ? "Young's modulus" : "Work-of-adhesion", path,
                             map->nx(), map->ny(), map->curves(), note.empty() ? "" : " " + note + "."),
                 {800, 700});
    } catch (const InvalidArgument& e) {
      doc.paragraph(fmt::format("No map of {}: {}", path, e.what()));
      return;
    }
  }
}

void one_result(report::Document& doc, const std::string& path, const nlohmann::json& j,
                const std::vector<FitRow>& rows) {
  constexpr std::size_t kMaxRows = 50;
  const Scale s = modulus_scale(rows);
  std::vector<std::string> models;
  for (const auto& r : rows)
    if (std::find(models.begin(), models.end(), r.model) == models.end()) models.push_back(r.model);
  std::string model_list;
  for (const auto& m : models) model_list += (model_list.empty() ? "" : ", ") + m;
  const auto converged = std::count_if(rows.begin(), rows.end(), [](const FitRow& r) { return r.converged; });
  doc.heading(path, 3);
  doc.paragraph(fmt::format("{} curves fitted ({} converged), model {}. E* is the reduced modulus, E the sample's "
                            "Young's modulus from E*, the sample's Poisson ratio and the probe (rigid unless given), "
                            "W the work of adhesion of the adhesive models.",
                            rows.size(), converged, model_list));
  doc.table(curve_table(rows, s, kMaxRows));
  if (rows.size() > kMaxRows)
    doc.paragraph(fmt::format("... and {} more curves (the table lists the first {}).", rows.size() - kMaxRows, kMaxRows));
  if (auto g = j.find("groups"); g != j.end() && g->is_array() && !g->empty()) doc.table(group_table(*g, s));
  maps(doc, rows, path);
}

}  // namespace

std::optional<nlohmann::json> read_fit_result(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  auto c = j.find("curves");
  auto o = j.find("options");
  if (c == j.end() || !c->is_array() || o == j.end() || !o->is_object() || !o->contains("model")) return std::nullopt;
  return j;
}

std::size_t fit_sections(report::Document& doc, const std::vector<std::pair<std::string, nlohmann::json>>& results,
                         std::vector<FileError>& errors) {
  std::size_t ok = 0;
  bool headed = false;
  for (const auto& [path, j] : results) {
    std::vector<FitRow> rows;
    const auto& curves = j["curves"];
    for (std::size_t i = 0; i < curves.size(); ++i) {
      try {
        rows.push_back(read_row(path, curves[i], i));
      } catch (const Error& e) {
        errors.push_back({path, e.what()});
      }
    }
    if (rows.empty()) {
      errors.push_back({path, fmt::format("{}: no fitted curve in the afm fit result", path)});
      continue;
    }
    if (!headed) {
      doc.heading("Contact-mechanics fits (afm fit)");
      headed = true;
    }
    doc.setting(fmt::format("afm fit options ({})", path), j["options"].dump());
    one_result(doc, path, j, rows);
    ++ok;
  }
  return ok;
}

}  // namespace afm::cli
