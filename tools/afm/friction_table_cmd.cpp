// afm friction table (also `afm table friction`): the thesis-style friction table, pair x
// environment (docs/friction.md); read_records, the friction records of any result-like file.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"
#include "option_ranges.hpp"
#include "output.hpp"

namespace afm::cli::friction_cli {

namespace fr = afm::friction;

std::vector<fr::FrictionRecord> read_records(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ParseError(file, {}, "cannot open: no such file");
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const auto first = head.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (head[first] == '{' || head[first] == '[')) {
    return fr::read_friction_results_json(file);
  }
  if (head.rfind("# afm-friction-setpoint:", 0) == 0) {
    const auto s = fr::read_setpoint_series(file);
    const auto r = fr::analyze_setpoints(s);
    if (s.probe.empty() || s.sample.empty() || s.environment.empty()) {
      throw ParseError(file, {}, "friction table: the series needs probe, sample and environment keys");
    }
    return {fr::FrictionRecord{s.probe, s.sample, s.environment, r.mu, r.u95, file}};
  }
  return fr::read_friction_table_csv(file);
}

namespace {

struct TableCmd {
  std::vector<std::string> inputs;
  std::string format = "markdown";
  int digits = 3;
};

int run_table(const TableCmd& o) {
  const auto f = fr::parse_table_format(o.format);
  if (o.digits < 0 || o.digits > 10) throw InvalidArgument("--digits must be 0..10");
  std::vector<fr::FrictionRecord> recs;
  std::vector<FileError> errors;
  std::size_t ok = 0;
  for (const auto& file : o.inputs) {
    try {
      auto r = read_records(file);
      recs.insert(recs.end(), r.begin(), r.end());
      ++ok;
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    }
  }
  if (!recs.empty()) std::cout << fr::render_friction_table(recs, f, o.digits);
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void add_table_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<TableCmd>();
  auto* sub = fr_app->add_subcommand(
      "table", "Thesis-style friction table, pair x environment (like Table A.2); also reached as `afm table friction`");
  sub->add_option("--input", o->inputs, "Result JSON files, set-point series or Table A.2-style CSVs")->required();
  sub->add_option("--format", o->format, "markdown, csv, latex or json (default markdown)");
  sub->add_option("--digits", o->digits, "Decimals (default 3)");
  set_action(sub, [o] { return run_table(*o); });
}

}  // namespace afm::cli::friction_cli

namespace afm::cli {

int run_friction_table(const std::vector<std::string>& inputs, const std::string& format, int digits) {
  friction_cli::TableCmd t;
  t.inputs = inputs;
  t.format = format;
  t.digits = digits;
  return friction_cli::run_table(t);
}

}  // namespace afm::cli
