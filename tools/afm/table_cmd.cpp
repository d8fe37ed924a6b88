// afm table hamaker|pulloff --input RESULTS...: a thesis-style table (material pair x
// environment, mean +- 95 %) from `afm hamaker --json` or `afm pulloff --json` results,
// as Markdown, CSV, LaTeX or JSON.
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

namespace afm::cli {

namespace {

struct TableOptions {
  std::string kind;
  std::vector<std::string> inputs;
  std::string format = "markdown";
  int digits = 2;
  bool digits_given = false;
  bool json = false;
};

struct Entry {
  std::string row;
  std::string column;
  double mean = 0.0;
  double u95 = 0.0;
};

struct Table {
  std::string title;
  std::string unit;
  std::vector<std::string> rows;     // in first-seen order
  std::vector<std::string> columns;
  std::map<std::pair<std::string, std::string>, Entry> cells;
  void add(Entry e) {
    if (std::find(rows.begin(), rows.end(), e.row) == rows.end()) rows.push_back(e.row);
    if (std::find(columns.begin(), columns.end(), e.column) == columns.end()) columns.push_back(e.column);
    cells[{e.row, e.column}] = e;
  }
};

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(path, {}, "cannot open the result file");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    FileLocation w;
    w.byte_offset = e.byte;
    throw ParseError(path, w, std::string("not valid JSON (") + e.what() + ")");
  }
}

double num(const nlohmann::json& j, const char* key, const std::string& file, const std::string& where) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) {
    FileLocation w;
    w.entry = where + "." + key;
    throw ParseError(file, w, "expected a number, found none");
  }
  return it->get<double>();
}

std::string str(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

void add_hamaker(Table& t, const nlohmann::json& r, const std::string& file, const std::string& where) {
  std::string row = str(r, "material");
  if (row.empty()) row = str(r, "key");
  if (row.empty()) row = file;
  const std::string group = str(r, "group");
  if (!group.empty()) row += "(" + group + ")";
  std::string env = str(r, "environment");
  if (env.empty()) env = "-";
  const std::string model = upper(str(r, "model"));
  constexpr double u = 1e-20;
  t.add({row, env + " " + model, num(r, "hamaker_J", file, where) / u, num(r, "u95_J", file, where) / u});
  if (auto c = r.find("A131"); c != r.end() && c->is_object()) {
    t.add({row, env + " A131", num(*c, "hamaker_J", file, where + ".A131") / u,
           num(*c, "u95_J", file, where + ".A131") / u});
  }
}

void add_pulloff(Table& t, const nlohmann::json& root, const std::string& file, const std::string& env_label) {
  auto groups = root.find("groups");
  if (groups == root.end() || !groups->is_array()) {
    FileLocation w;
    w.entry = "groups";
    throw ParseError(file, w, "expected an `afm pulloff --json` result with a groups array, found none");
  }
  std::size_t i = 0;
  for (const auto& g : *groups) {
    const std::string where = fmt::format("groups[{}]", i++);
    std::string env = str(g, "environment");
    if (env.empty()) env = env_label.empty() ? "-" : env_label;
    const std::string key = str(g, "key").empty() ? where : str(g, "key");
    t.add({key, env + " delta (nm)", num(g, "mean_deflection_m", file, where) / 1e-9,
           num(g, "ci95_deflection_m", file, where) / 1e-9});
    if (g.contains("mean_force_N") && g["mean_force_N"].is_number() && g.contains("ci95_force_N") &&
        g["ci95_force_N"].is_number()) {
      t.add({key, env + " F (nN)", num(g, "mean_force_N", file, where) / 1e-9,
             num(g, "ci95_force_N", file, where) / 1e-9});
    }
    if (auto ps = g.find("populations"); ps != g.end() && ps->is_array() && ps->size() >= 2) {
      std::vector<const nlohmann::json*> pops;
      for (const auto& p : *ps) pops.push_back(&p);
      std::sort(pops.begin(), pops.end(), [&](auto* a, auto* b) {
        return num(*a, "mean_deflection_m", file, where) > num(*b, "mean_deflection_m", file, where);
      });
      for (std::size_t k = 0; k < pops.size(); ++k) {
        const std::string pw = fmt::format("{}.populations[{}]", where, k);
        t.add({fmt::format("{}({})", key, static_cast<char>('A' + k)), env + " delta (nm)",
               num(*pops[k], "mean_deflection_m", file, pw) / 1e-9, num(*pops[k], "ci95_deflection_m", file, pw) / 1e-9});
      }
    }
  }
}

std::string cell_text(const Table& t, const std::string& r, const std::string& c, int digits, const char* pm) {
  auto it = t.cells.find({r, c});
  if (it == t.cells.end()) return "-";
  return fmt::format("{:.{}f} {} {:.{}f}", it->second.mean, digits, pm, it->second.u95, digits);
}

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string latex_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '_' || c == '%' || c == '&' || c == '#') o += '\\';
    o += c;
  }
  return o;
}

int run_table(const TableOptions& o) {
  const std::string format = o.json ? std::string("json") : o.format;
  // Friction tables (Table A.2 style) are built by the friction code (friction_cmd.cpp).
  if (o.kind == "friction") return run_friction_table(o.inputs, format, o.digits_given ? o.digits : 3);
  if (o.kind != "hamaker" && o.kind != "pulloff")
    throw InvalidArgument("table: expected hamaker, pulloff or friction, found '" + o.kind + "'");
  if (format != "markdown" && format != "csv" && format != "latex" && format != "json")
    throw InvalidArgument("--format: expected markdown, csv, latex or json, found '" + o.format + "'");
  if (o.digits < 0 || o.digits > 10) throw InvalidArgument("--digits: expected 0..10");
  Table t;
  t.title = o.kind == "hamaker" ? "Hamaker constants (x 1e-20 J), mean +- 95 %"
                                : "Pull-off deflection (nm) and force (nN), mean +- 95 % of the mean";
  std::vector<FileError> errors;
  std::size_t ok = 0;
  for (const auto& spec : o.inputs) {
    std::string file = spec, env;
    if (o.kind == "pulloff") {
      if (auto at = spec.rfind('@'); at != std::string::npos) {
        file = spec.substr(0, at);
        env = to_valid_utf8(spec.substr(at + 1));  // a label for the table, not a path
      }
    }
    try {
      const nlohmann::json j = read_json(file);
      if (o.kind == "hamaker") {
        if (j.is_object() && j.contains("results") && j["results"].is_array()) {
          std::size_t i = 0;
          for (const auto& r : j["results"]) add_hamaker(t, r, file, fmt::format("results[{}]", i++));
        } else if (j.is_object()) {
          add_hamaker(t, j, file, "");
        } else {
          throw ParseError(file, {}, "expected an `afm hamaker --json` result object");
        }
      } else {
        add_pulloff(t, j, file, env);
      }
      ++ok;
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    }
  }
  if (format == "json") {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : t.rows) {
      nlohmann::json cells = nlohmann::json::object();
      for (const auto& c : t.columns) {
        auto it = t.cells.find({r, c});
        if (it != t.cells.end()) cells[c] = {{"mean", it->second.mean}, {"u95", it->second.u95}};
      }
      rows.push_back({{"row", r}, {"cells", cells}});
    }
    nlohmann::json out{{"title", t.title}, {"columns", t.columns}, {"rows", rows}, {"errors", errors_json(errors)}};
    std::cout << out.dump(2) << "\n";
  } else if (format == "csv") {
    std::cout << "row";
    for (const auto& c : t.columns) std::cout << "," << csv_quote(c) << "," << csv_quote(c + " u95");
    std::cout << "\n";
    for (const auto& r : t.rows) {
      std::cout << csv_quote(r);
      for (const auto& c : t.columns) {
        auto it = t.cells.find({r, c});
        if (it == t.cells.end()) std::cout << ",,";
        else std::cout << fmt::format(",{:.{}f},{:.{}f}", it->second.mean, o.digits, it->second.u95, o.digits);
      }
      std::cout << "\n";
    }
  } else if (format == "latex") {
    std::cout << "% " << t.title << "\n\\begin{tabular}{l" << std::string(t.columns.size(), 'c') << "}\n\\hline\n";
    std::cout << "Material";
    for (const auto& c : t.columns) std::cout << " & " << latex_escape(c);
    std::cout << " \\\\\n\\hline\n";
    for (const auto& r : t.rows) {
      std::cout << latex_escape(r);
      for (const auto& c : t.columns) {
        auto it = t.cells.find({r, c});
        if (it == t.cells.end()) std::cout << " & --";
        else std::cout << fmt::format(" & ${:.{}f} \\pm {:.{}f}$", it->second.mean, o.digits, it->second.u95, o.digits);
      }
      std::cout << " \\\\\n";
    }
    std::cout << "\\hline\n\\end{tabular}\n";
  } else {
    std::cout << "**" << t.title << "**\n\n| Material |";
    for (const auto& c : t.columns) std::cout << " " << c << " |";
    std::cout << "\n|---|";
    for (std::size_t i = 0; i < t.columns.size(); ++i) std::cout << "---|";
    std::cout << "\n";
    for (const auto& r : t.rows) {
      std::cout << "| " << r << " |";
      for (const auto& c : t.columns) std::cout << " " << cell_text(t, r, c, o.digits, "±") << " |";
      std::cout << "\n";
    }
  }
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void setup_table(CLI::App& app) {
  auto o = std::make_shared<TableOptions>();
  auto* sub = app.add_subcommand("table", "Thesis-style table (material x environment, mean ± 95 %) from results");
  sub->add_option("kind", o->kind,
                  "hamaker, pulloff or friction (`afm table friction` is the same command as `afm friction table`)")
      ->required();
  sub->add_option("--input", o->inputs,
                  "Result files: `afm hamaker --json` or `afm pulloff --json` outputs (FILE[@ENVIRONMENT]); for "
                  "friction: set-point series, `afm friction setpoint --json` results or Table A.2-style CSV")
      ->required();
  sub->add_option("--format", o->format, "markdown (default), csv, latex or json");
  sub->add_flag("--json", o->json, "Same as --format json");
  auto* digits = sub->add_option("--digits", o->digits, "Decimals printed (default 2 as the thesis; 3 for friction)");
  sub->footer(kExitCodesHelp);
  set_action(sub, [o, digits] {
    o->digits_given = digits->count() > 0;
    return run_table(*o);
  });
}

}  // namespace afm::cli
