// Macro-scale direct shear (thesis eq. 4.6), the thesis-style friction table (Table A.2)
// and the micro/macro comparison (thesis Fig. 4.18).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "friction/stats.hpp"
#include "friction/table_io.hpp"
#include "core/text.hpp"

namespace afm::friction {

namespace {
using text::LineCursor;
using text::number_cell;
using text::split_cells;
using text::trim;
}  // namespace

// ---------------------------------------------------------------------------------------
// Direct shear

std::vector<ShearPoint> parse_direct_shear(std::string_view text, const std::string& file) {
  const auto t = detail::parse_unit_table(text, file,
                                          {{"normal_stress_", units::dim::pressure, "normal_stress_kPa"},
                                           {"shear_stress_", units::dim::pressure, "shear_stress_kPa"}},
                                          "direct-shear reader");
  std::vector<ShearPoint> out;
  for (std::size_t i = 0; i < t.lines.size(); ++i) out.push_back({t.columns[0][i], t.columns[1][i]});
  return out;
}

std::vector<ShearPoint> read_direct_shear(const std::filesystem::path& path) {
  return parse_direct_shear(text::load_text(path.string(), "direct-shear reader"), path.string());
}

MacroResult analyze_direct_shear(const std::vector<ShearPoint>& data) {
  std::vector<double> x, y;
  std::set<double> loads;
  for (const auto& p : data) {
    x.push_back(p.normal_stress_Pa);
    y.push_back(p.shear_stress_Pa);
    loads.insert(p.normal_stress_Pa);
  }
  if (data.size() < 3 || loads.size() < 2) {
    throw InvalidArgument(fmt::format(
        "friction macro: need at least 3 points at 2 or more normal stresses, found {} points at {}",
        data.size(), loads.size()));
  }
  // Mohr-Coulomb failure line tau_u = c + mu sigma_n; mu = d tau_u / d sigma_n (thesis eq. 4.6).
  const auto f = detail::fit_line(x, y);
  MacroResult r;
  r.n = data.size();
  r.loads = loads.size();
  r.mu = f.slope;
  r.cohesion_Pa = f.intercept;
  const double t = detail::t_quantile(0.95, f.dof());
  r.u95 = t * f.slope_se;
  r.cohesion_u95_Pa = t * f.intercept_se;
  double my = 0.0;
  for (double v : y) my += v;
  my /= static_cast<double>(y.size());
  double sst = 0.0;
  for (double v : y) sst += (v - my) * (v - my);
  const double ssr = f.residual_sd * f.residual_sd * f.dof();
  r.r_squared = sst > 0.0 ? 1.0 - ssr / sst : 1.0;
  return r;
}

// ---------------------------------------------------------------------------------------
// Wide CSV tables

namespace {

struct Wide {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> lines;
};

Wide read_wide(const std::filesystem::path& path, std::string_view reader) {
  const std::string file = path.string();
  const std::string text = text::load_text(file, reader);
  text::require_text(text, file, reader);
  Wide w;
  LineCursor cur(text);
  std::string_view line;
  std::vector<std::string_view> cells;
  while (cur.next(line)) {
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    split_cells(t, ',', cells);
    std::vector<std::string> row(cells.begin(), cells.end());
    if (w.header.empty()) {
      w.header = std::move(row);
      continue;
    }
    if (row.size() != w.header.size()) {
      FileLocation where;
      where.line = cur.line_number();
      throw ParseError(file, where, fmt::format("{}: expected {} cells as in the header, found {}", reader,
                                                w.header.size(), row.size()));
    }
    w.rows.push_back(std::move(row));
    w.lines.push_back(cur.line_number());
  }
  if (w.header.size() < 2) throw ParseError(file, {}, std::string(reader) + ": no header row with 2+ columns");
  return w;
}

}  // namespace

std::vector<FrictionRecord> read_friction_table_csv(const std::filesystem::path& path) {
  const Wide w = read_wide(path, "friction table reader");
  const std::string file = path.string();
  if (w.header[0] != "pair") {
    FileLocation where;
    where.line = 1;
    throw ParseError(file, where, "friction table reader: first column must be 'pair', found '" + w.header[0] + "'");
  }
  std::vector<FrictionRecord> out;
  for (std::size_t r = 0; r < w.rows.size(); ++r) {
    const std::string& pair = w.rows[r][0];
    const auto slash = pair.find('/');
    FileLocation where;
    where.line = w.lines[r];
    where.column = 1;
    if (slash == std::string::npos) {
      throw ParseError(file, where, "friction table reader: pair '" + pair + "' is not probe/sample");
    }
    for (std::size_t c = 1; c < w.header.size(); ++c) {
      if (trim(w.rows[r][c]).empty() || w.rows[r][c] == "-") continue;
      FrictionRecord rec;
      rec.probe = pair.substr(0, slash);
      rec.sample = pair.substr(slash + 1);
      rec.environment = w.header[c];
      rec.mu = number_cell(w.rows[r][c], file, w.lines[r], c + 1, w.header[c]);
      rec.source = file;
      out.push_back(rec);
    }
  }
  return out;
}

std::vector<FrictionRecord> read_friction_results_json(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string text = text::load_text(file, "friction results reader");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    FileLocation where;
    where.byte_offset = e.byte;
    throw ParseError(file, where, std::string("friction results reader: not JSON: ") + e.what());
  }
  std::vector<nlohmann::json> items;
  if (j.is_object() && j.contains("results") && j["results"].is_array()) {
    for (const auto& x : j["results"]) items.push_back(x);
  } else if (j.is_array()) {
    for (const auto& x : j) items.push_back(x);
  } else {
    items.push_back(j);
  }
  std::vector<FrictionRecord> out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto& x = items[i];
    FileLocation where;
    where.entry = fmt::format("result {}", i);
    auto str = [&](const char* key) -> std::string {
      if (!x.is_object() || !x.contains(key) || !x[key].is_string() || x[key].get<std::string>().empty()) {
        throw ParseError(file, where, std::string("friction results reader: missing string '") + key + "'");
      }
      return x[key].get<std::string>();
    };
    FrictionRecord r;
    r.probe = str("probe");
    r.sample = str("sample");
    r.environment = str("environment");
    if (!x.contains("mu") || !x["mu"].is_number()) {
      throw ParseError(file, where, "friction results reader: missing number 'mu'");
    }
    r.mu = x["mu"].get<double>();
    if (x.contains("u95") && x["u95"].is_number()) r.u95 = x["u95"].get<double>();
    r.source = x.contains("file") && x["file"].is_string() ? x["file"].get<std::string>() : file;
    out.push_back(r);
  }
  return out;
}

TableFormat parse_table_format(std::string_view name) {
  if (name == "markdown" || name == "md") return TableFormat::markdown;
  if (name == "csv") return TableFormat::csv;
  if (name == "latex" || name == "tex") return TableFormat::latex;
  if (name == "json") return TableFormat::json;
  throw InvalidArgument("--format: unknown table format '" + std::string(name) +
                        "' (expected markdown, csv, latex or json)");
}

std::string render_friction_table(const std::vector<FrictionRecord>& records, TableFormat f, int digits) {
  std::vector<std::string> pairs, envs;
  std::map<std::pair<std::string, std::string>, const FrictionRecord*> cell;
  for (const auto& r : records) {
    const std::string p = r.pair();
    if (std::find(pairs.begin(), pairs.end(), p) == pairs.end()) pairs.push_back(p);
    if (std::find(envs.begin(), envs.end(), r.environment) == envs.end()) envs.push_back(r.environment);
    auto key = std::make_pair(p, r.environment);
    if (auto it = cell.find(key); it != cell.end()) {
      throw InvalidArgument("friction table: two results for " + p + " in " + r.environment + " (" +
                            it->second->source + " and " + r.source + ")");
    }
    cell[key] = &r;
  }
  auto value = [&](const FrictionRecord* r, bool latex) -> std::string {
    if (r == nullptr) return latex ? "--" : "-";
    std::string s = fmt::format("{:.{}f}", r->mu, digits);
    if (r->u95) s += (latex ? " $\\pm$ " : " ± ") + fmt::format("{:.{}f}", *r->u95, digits);
    return s;
  };
  auto get = [&](const std::string& p, const std::string& e) -> const FrictionRecord* {
    auto it = cell.find({p, e});
    return it == cell.end() ? nullptr : it->second;
  };
  std::string out;
  switch (f) {
    case TableFormat::markdown: {
      out += "| pair |";
      for (const auto& e : envs) out += fmt::format(" {} |", e);
      out += "\n|---|";
      for (std::size_t i = 0; i < envs.size(); ++i) out += "---|";
      out += "\n";
      for (const auto& p : pairs) {
        out += fmt::format("| {} |", p);
        for (const auto& e : envs) out += fmt::format(" {} |", value(get(p, e), false));
        out += "\n";
      }
      break;
    }
    case TableFormat::csv: {
      out += "pair";
      for (const auto& e : envs) out += fmt::format(",{},{}_u95", e, e);
      out += "\n";
      for (const auto& p : pairs) {
        out += p;
        for (const auto& e : envs) {
          const auto* r = get(p, e);
          out += r ? fmt::format(",{:.{}f}", r->mu, digits) : std::string(",");
          out += r && r->u95 ? fmt::format(",{:.{}f}", *r->u95, digits) : std::string(",");
        }
        out += "\n";
      }
      break;
    }
    case TableFormat::latex: {
      auto esc = [](std::string s) {
        std::string o;
        for (char c : s) {
          if (c == '_' || c == '%' || c == '&' || c == '#') o += '\\';
          o += c;
        }
        return o;
      };
      out += "\\begin{tabular}{l" + std::string(envs.size(), 'c') + "}\n\\hline\nPair";
      for (const auto& e : envs) out += fmt::format(" & {}", esc(e));
      out += " \\\\\n\\hline\n";
      for (const auto& p : pairs) {
        out += esc(p);
        for (const auto& e : envs) out += fmt::format(" & {}", value(get(p, e), true));
        out += " \\\\\n";
      }
      out += "\\hline\n\\end{tabular}\n";
      break;
    }
    case TableFormat::json: {
      nlohmann::json j;
      j["environments"] = envs;
      j["rows"] = nlohmann::json::array();
      for (const auto& p : pairs) {
        nlohmann::json row;
        row["pair"] = p;
        for (const auto& e : envs) {
          const auto* r = get(p, e);
          if (!r) {
            row[e] = nullptr;
            continue;
          }
          nlohmann::json c;
          c["mu"] = r->mu;
          c["u95"] = r->u95 ? nlohmann::json(*r->u95) : nlohmann::json(nullptr);
          row[e] = c;
        }
        j["rows"].push_back(row);
      }
      out = j.dump(2) + "\n";
      break;
    }
  }
  return out;
}

std::vector<MacroRecord> read_macro_table_csv(const std::filesystem::path& path) {
  const Wide w = read_wide(path, "macro friction table reader");
  const std::string file = path.string();
  if (w.header[0] != "pc_content_pct") {
    FileLocation where;
    where.line = 1;
    throw ParseError(file, where, "macro friction table reader: first column must be 'pc_content_pct', found '" +
                                      w.header[0] + "'");
  }
  std::vector<MacroRecord> out;
  for (std::size_t r = 0; r < w.rows.size(); ++r) {
    const double pc = number_cell(w.rows[r][0], file, w.lines[r], 1, "pc_content_pct");
    for (std::size_t c = 1; c < w.header.size(); ++c) {
      std::string with = w.header[c];
      if (with.rfind("with_", 0) == 0) with = with.substr(5);
      if (trim(w.rows[r][c]).empty() || w.rows[r][c] == "-") continue;
      out.push_back({with, pc, number_cell(w.rows[r][c], file, w.lines[r], c + 1, w.header[c])});
    }
  }
  return out;
}

Comparison compare_micro_macro(const std::vector<FrictionRecord>& micro, const std::vector<MacroRecord>& macro,
                               const std::string& environment,
                               const std::vector<std::pair<std::string, std::string>>& aliases) {
  auto micro_name = [&](const std::string& macro_name) {
    for (const auto& [a, b] : aliases)
      if (a == macro_name) return b;
    return macro_name;
  };
  Comparison c;
  c.environment = environment;
  std::vector<const FrictionRecord*> env;
  for (const auto& r : micro)
    if (r.environment == environment) env.push_back(&r);
  if (env.empty()) {
    throw InvalidArgument("friction compare: no micro-scale values for environment '" + environment + "'");
  }
  if (macro.empty()) throw InvalidArgument("friction compare: no macro-scale values");
  // Materials: PC (100 % PC row) and each blend partner at 0 % PC.
  std::vector<std::pair<std::string, std::optional<double>>> mats;
  std::optional<double> pc;
  for (const auto& m : macro)
    if (m.pc_content_pct == 100.0) pc = m.mu;  // the same value in every column of Table B.7
  mats.emplace_back("PC", pc);
  for (const auto& m : macro) {
    if (m.pc_content_pct != 0.0) continue;
    mats.emplace_back(m.with, m.mu);
  }
  std::vector<double> all_micro, all_macro;
  for (const auto* r : env) all_micro.push_back(r->mu);
  for (const auto& [name, mu] : mats)
    if (mu) all_macro.push_back(*mu);
  for (const auto& [name, mu] : mats) {
    MaterialComparison mc;
    mc.material = name;
    mc.macro = mu;
    const std::string mn = micro_name(name);
    if (mn != name) mc.material = name + " (micro: " + mn + ")";
    double sum = 0.0;
    for (const auto* r : env) {
      if (r->probe != mn && r->sample != mn) continue;
      ++mc.micro_pairs;
      sum += r->mu;
      mc.micro_min = mc.micro_min ? std::min(*mc.micro_min, r->mu) : r->mu;
      mc.micro_max = mc.micro_max ? std::max(*mc.micro_max, r->mu) : r->mu;
      if (r->probe == mn && r->sample == mn) mc.micro_self = r->mu;
    }
    const std::optional<double> ref =
        mc.micro_self ? mc.micro_self
                      : (mc.micro_pairs > 0 ? std::optional<double>(sum / static_cast<double>(mc.micro_pairs))
                                            : std::nullopt);
    if (ref && mu && *ref > 0.0) mc.ratio = *mu / *ref;
    c.materials.push_back(mc);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  c.micro_min = *std::min_element(all_micro.begin(), all_micro.end());
  c.micro_max = *std::max_element(all_micro.begin(), all_micro.end());
  if (all_macro.empty()) throw InvalidArgument("friction compare: no macro value for a pure material");
  c.macro_min = *std::min_element(all_macro.begin(), all_macro.end());
  c.macro_max = *std::max_element(all_macro.begin(), all_macro.end());
  const double mm = median(all_micro);
  if (mm > 0.0) c.orders_of_magnitude = std::log10(median(all_macro) / mm);
  return c;
}

}  // namespace afm::friction
