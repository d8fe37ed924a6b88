// Reproduction of the thesis' Tables 3.2, 3.3, 3.6 and 3.7 (Lomboy 2012, chapter 3).
#include "afm/thesis.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/forces.hpp"
#include "core/text.hpp"

namespace afm::thesis {

namespace fs = std::filesystem;

std::string MeasurementRow::label() const {
  return material + (group.empty() ? "" : "(" + group + ")") + " " + environment;
}

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  FileLocation w;
  w.entry = name;
  throw ParseError(file, w, "expected a column '" + name + "' in the header, found none");
}

CsvTable read_csv(const fs::path& path) {
  CsvTable t;
  t.file = path.string();
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(t.file, {}, "cannot open the file");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  text::require_text(text, t.file, "thesis table");
  text::LineCursor cur(text);
  std::string_view line;
  std::vector<std::string_view> cells;
  while (cur.next(line)) {
    line = text::trim(line);
    if (line.empty() || line.front() == '#') continue;
    text::split_cells(line, ',', cells);
    std::vector<std::string> row(cells.begin(), cells.end());
    if (t.header.empty()) {
      t.header = std::move(row);
      continue;
    }
    if (row.size() != t.header.size()) {
      FileLocation w;
      w.line = cur.line_number();
      throw ParseError(t.file, w, fmt::format("expected {} cells (as the header), found {}",
                                              t.header.size(), row.size()));
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(cur.line_number());
  }
  if (t.header.empty()) throw ParseError(t.file, {}, "expected a header line, found none");
  return t;
}

namespace {

double number(const CsvTable& t, std::size_t r, std::size_t c) {
  return text::number_cell(t.rows[r][c], t.file, t.lines[r], c + 1, t.header[c]);
}

std::optional<double> optional_number(const CsvTable& t, std::size_t r, std::size_t c) {
  if (text::trim(t.rows[r][c]).empty()) return std::nullopt;
  return number(t, r, c);
}

int decimals_of(const std::string& text) {
  const auto dot = text.find('.');
  if (dot == std::string::npos) return 0;
  return static_cast<int>(text.size() - dot - 1);
}

}  // namespace

const ReferenceMaterial& ThesisData::material(const std::string& name) const {
  for (const auto& m : materials)
    if (m.material == name) return m;
  throw InvalidArgument("thesis data: no material '" + name + "' in table_3_3_reference_materials.csv");
}

ThesisData load(const fs::path& dir) {
  ThesisData d;
  d.dir = dir;
  if (!fs::is_directory(dir)) {
    throw InvalidArgument("thesis data: folder " + dir.string() +
                          " not found (expected data/thesis/ of the libafm sources; give --data)");
  }
  const CsvTable in = read_csv(dir / "table_3_4_3_5_measurement_inputs.csv");
  const std::size_t cm = in.column("material"), cg = in.column("group"), ce = in.column("environment"),
                    cd = in.column("delta_nm"), cdu = in.column("delta_u95_nm"), ck = in.column("k_N_per_m"),
                    cku = in.column("k_u95_N_per_m"), cr = in.column("R_nm"), cru = in.column("R_u95_nm");
  for (std::size_t r = 0; r < in.rows.size(); ++r) {
    MeasurementRow m;
    m.material = in.rows[r][cm];
    m.group = in.rows[r][cg];
    m.environment = in.rows[r][ce];
    m.deflection_m = number(in, r, cd) * 1e-9;
    m.deflection_u95_m = number(in, r, cdu) * 1e-9;
    m.spring_constant_N_per_m = number(in, r, ck);
    m.spring_constant_u95_N_per_m = number(in, r, cku);
    m.radius_m = number(in, r, cr) * 1e-9;
    m.radius_u95_m = number(in, r, cru) * 1e-9;
    d.inputs.push_back(std::move(m));
  }
  d.published_3_3 = read_csv(dir / "table_3_3_reference_materials.csv");
  const CsvTable& t3 = d.published_3_3;
  const std::size_t tm = t3.column("material"), te = t3.column("E_GPa"), tn = t3.column("poisson"),
                    ta = t3.column("A12_air_1e-20J"), tw = t3.column("A12_water_1e-20J");
  for (std::size_t r = 0; r < t3.rows.size(); ++r) {
    ReferenceMaterial m;
    m.material = t3.rows[r][tm];
    m.E_Pa = number(t3, r, te) * 1e9;
    m.nu = number(t3, r, tn);
    if (auto a = optional_number(t3, r, ta)) m.hamaker_air_J = *a * 1e-20;
    if (auto a = optional_number(t3, r, tw)) m.hamaker_water_J = *a * 1e-20;
    d.materials.push_back(std::move(m));
  }
  d.published_3_2 = read_csv(dir / "table_3_2_pulloff_forces.csv");
  d.published_3_6_3_7 = read_csv(dir / "table_3_6_3_7_hamaker.csv");
  return d;
}

std::string_view to_string(Verdict v) {
  switch (v) {
    case Verdict::equal: return "equal";
    case Verdict::named_inconsistency: return "named inconsistency";
    case Verdict::mismatch: return "MISMATCH";
    case Verdict::within_sampling_error: return "within sampling error";
  }
  return "MISMATCH";
}

const std::vector<NamedInconsistency>& named_inconsistencies() {
  // methods.md section 3, "Known inconsistencies in the thesis tables".
  static const std::vector<NamedInconsistency> list{
      {"3.7", "GGBFS", "", "water", "A132", "jkr_u95", 0.71, 0.34,
       "thesis inconsistency: GGBFS water JKR +-0.71 does not follow from its own inputs "
       "(they give 0.34, 4/3 of the DMT +-0.25)"},
      {"3.7", "GGBFS", "", "water", "A131", "dmt_u95", 0.09, 0.08,
       "thesis inconsistency: GGBFS water A131 +-0.09 (its inputs give 0.08 by eq. 3.9)"},
      {"3.2", "PC", "A", "water", "force", "force_u95_nN", 2.28, 2.27,
       "thesis inconsistency: PC(A) water force +-2.28 (k u_delta = 0.221 x 10.29 = 2.27)"},
      {"3.6", "GGBFS", "", "air", "A12", "dmt", 5.15, 5.16,
       "thesis inconsistency: GGBFS air DMT 5.15 (its inputs give 5.1626, i.e. 5.16)"},
      // Not in methods.md's list: found by this reproduction. A132^2 / 4.85 is 0.1264 from
      // the inputs and 0.1254 from the printed A132 = 0.78; neither rounds to 0.12.
      {"3.7", "GGBFS", "", "water", "A131", "dmt", 0.12, 0.13,
       "thesis inconsistency (found by this reproduction; not among the four listed in "
       "docs/methods.md): GGBFS water A131 "
       "0.12; eq. 3.9 gives 0.1264 from the inputs and 0.1254 from the printed A132 = 0.78, "
       "both 0.13",
       false},
  };
  return list;
}

std::size_t Report::count(Verdict v) const {
  return static_cast<std::size_t>(
      std::count_if(cells.begin(), cells.end(), [v](const Cell& c) { return c.verdict == v; }));
}

bool Report::ok() const { return problems.empty() && count(Verdict::mismatch) == 0; }

namespace {

bool rounds_to(double computed, double published, int decimals) {
  const double half = 0.5 * std::pow(10.0, -decimals);
  return std::abs(computed - published) <= half * (1.0 + 1e-9);
}

struct Comparer {
  explicit Comparer(Report& r) : report(r) {}
  Report& report;
  std::vector<bool> named_seen = std::vector<bool>(named_inconsistencies().size(), false);
  std::vector<const MeasurementRow*> cell_inputs;  ///< per cell of report.cells

  void add(const std::string& table, const MeasurementRow* in, const std::string& kind,
           const std::string& row, const std::string& column, double computed,
           const std::string& published_text, const std::string& file, std::size_t line,
           std::string note = {}) {
    Cell c;
    c.table = table;
    c.row = row;
    c.column = column;
    c.computed = computed;
    c.published_text = published_text;
    c.decimals = decimals_of(published_text);
    c.published = text::number_cell(published_text, file, line, 0, column);
    c.note = std::move(note);
    c.verdict = rounds_to(computed, c.published, c.decimals) ? Verdict::equal : Verdict::mismatch;
    if (c.verdict == Verdict::mismatch && in && in->curves == 0) match_named(c, *in, kind);
    report.cells.push_back(std::move(c));
    cell_inputs.push_back(in);
  }

  // A known inconsistency of the thesis: only on a row computed from the thesis' own inputs.
  void match_named(Cell& c, const MeasurementRow& in, const std::string& kind) {
    const auto& named = named_inconsistencies();
    for (std::size_t i = 0; i < named.size(); ++i) {
      const auto& n = named[i];
      if (n.table == c.table && n.material == in.material && n.group == in.group &&
          n.environment == in.environment && n.kind == kind && n.column == c.column &&
          rounds_to(n.published, c.published, c.decimals) && rounds_to(c.computed, n.from_inputs, c.decimals)) {
        c.verdict = Verdict::named_inconsistency;
        c.note = n.description;
        named_seen[i] = true;
      }
    }
  }

  // Campaign rows: a difference inside the campaign's own 95 % interval is sampling error.
  void judge_sampling_error() {
    auto& cells = report.cells;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      Cell& c = cells[i];
      const MeasurementRow* in = cell_inputs[i];
      if (c.verdict != Verdict::mismatch || !in || in->curves < 2) continue;
      const double diff = std::abs(c.computed - c.published);
      const double rounding = 0.5 * std::pow(10.0, -c.decimals);
      const auto u95 = c.column.find("_u95");
      double allowed = 0.0;
      std::string why;
      if (u95 != std::string::npos) {
        // Relative standard error of an SD from n values: 1 / sqrt(2 (n - 1)).
        const double rel = 1.96 / std::sqrt(2.0 * static_cast<double>(in->curves - 1));
        allowed = rel * c.computed;
        why = fmt::format("a 95 % half-width from {} curves is itself uncertain by +-{:.0f} %", in->curves,
                          100.0 * rel);
      } else {
        const std::string partner = partner_column(c.column);
        const Cell* p = find_cell(c.table, c.row, partner);
        if (!p) continue;
        allowed = p->computed;
        why = fmt::format("inside the campaign's own 95 % interval +-{:.{}f} ({} curves)", p->computed,
                          c.decimals, in->curves);
      }
      if (diff > allowed + rounding) continue;
      c.verdict = Verdict::within_sampling_error;
      c.note = fmt::format("{} vs published {}: {}", fmt::format("{:.{}f}", c.computed, c.decimals),
                           c.published_text, why);
    }
  }

  // "dmt" -> "dmt_u95", "force_nN" -> "force_u95_nN".
  static std::string partner_column(const std::string& column) {
    const auto us = column.rfind("_nN");
    if (us != std::string::npos && us + 3 == column.size()) return column.substr(0, us) + "_u95_nN";
    return column + "_u95";
  }

  const Cell* find_cell(const std::string& table, const std::string& row, const std::string& column) const {
    for (const auto& c : report.cells)
      if (c.table == table && c.row == row && c.column == column) return &c;
    return nullptr;
  }
};

const MeasurementRow* find_input(const std::vector<MeasurementRow>& inputs, const std::string& material,
                                 const std::string& group, const std::string& env) {
  for (const auto& m : inputs)
    if (m.material == material && m.group == group && m.environment == env) return &m;
  return nullptr;
}

contact::HamakerRequest request_for(const MeasurementRow& m, contact::ModelChoice model,
                                    const ReproduceOptions& o, bool mc) {
  contact::HamakerRequest q;
  q.deflection_m = m.deflection_m;
  q.deflection_u_m = m.deflection_u95_m;
  q.spring_constant_N_per_m = m.spring_constant_N_per_m;
  q.spring_constant_u_N_per_m = m.spring_constant_u95_N_per_m;
  q.radius_m = m.radius_m;
  q.radius_u_m = m.radius_u95_m;
  q.cutoff_m = forces::kDefaultCutoff_m;
  q.cutoff_u_rel = kCutoffRelativeU95;
  q.stated = uncertainty::Stated::expanded95;  // thesis convention (eq. 3.8)
  q.model = model;
  q.monte_carlo = mc && o.monte_carlo;
  q.mc = o.mc;
  return q;
}

uncertainty::MonteCarloResult scaled(uncertainty::MonteCarloResult r, double unit) {
  r.mean /= unit;
  r.standard_deviation /= unit;
  r.median /= unit;
  r.low /= unit;
  r.high /= unit;
  r.shortest_low /= unit;
  r.shortest_high /= unit;
  r.gum_delta /= unit;
  return r;
}

}  // namespace

Report reproduce(const ThesisData& data, const ReproduceOptions& options) {
  return reproduce_from_inputs(data, data.inputs, options, "thesis Tables 3.3-3.5", true);
}

Report reproduce_from_inputs(const ThesisData& data, const std::vector<MeasurementRow>& inputs,
                             const ReproduceOptions& options, std::string label, bool expect_named) {
  Report rep;
  rep.inputs_label = std::move(label);
  Comparer cmp(rep);
  constexpr double kHU = 1e-20;

  // Table 3.2: F = k delta (eq. 3.1); the printed +- is k u_delta (omits u_k).
  {
    const CsvTable& t = data.published_3_2;
    const std::size_t cm = t.column("material"), cg = t.column("group"), ce = t.column("environment"),
                      cf = t.column("force_nN"), cu = t.column("force_u95_nN");
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const MeasurementRow* in = find_input(inputs, t.rows[r][cm], t.rows[r][cg], t.rows[r][ce]);
      const std::string row = t.rows[r][cm] + (t.rows[r][cg].empty() ? "" : "(" + t.rows[r][cg] + ")") +
                              " " + t.rows[r][ce];
      if (!in) {
        rep.problems.push_back("Table 3.2 row " + row + ": no measurement inputs");
        continue;
      }
      const double f = in->spring_constant_N_per_m * in->deflection_m / 1e-9;
      const double u = in->spring_constant_N_per_m * in->deflection_u95_m / 1e-9;
      const double full = std::hypot(u, in->deflection_m * in->spring_constant_u95_N_per_m / 1e-9);
      cmp.add("3.2", in, "force", row, "force_nN", f, t.rows[r][cf], t.file, t.lines[r]);
      cmp.add("3.2", in, "force", row, "force_u95_nN", u, t.rows[r][cu], t.file, t.lines[r],
              fmt::format("k u_delta as printed; with u_k too: {:.2f}", full));
    }
  }

  // Table 3.3: Tabor parameter, thesis convention, R = 35 nm, D0 = 0.165 nm, vs Si3N4.
  {
    const CsvTable& t = data.published_3_3;
    const ReferenceMaterial& probe = data.material(data.probe_material);
    const std::size_t cm = t.column("material"), ca = t.column("tabor_air"), cw = t.column("tabor_water");
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const ReferenceMaterial& m = data.material(t.rows[r][cm]);
      if (m.material == data.probe_material) continue;
      const double estar = forces::effective_modulus(probe.E_Pa, probe.nu, m.E_Pa, m.nu);
      for (auto [col, a] : {std::pair{ca, m.hamaker_air_J}, std::pair{cw, m.hamaker_water_J}}) {
        if (!a || t.rows[r][col].empty()) continue;
        const double mu = contact::tabor_parameter(*a, kTable33Radius_m, estar, forces::kDefaultCutoff_m,
                                                   contact::TaborConvention::thesis);
        const double mu_w = contact::tabor_parameter(*a, kTable33Radius_m, estar, forces::kDefaultCutoff_m,
                                                     contact::TaborConvention::work_of_adhesion);
        cmp.add("3.3", nullptr, "tabor", m.material, t.header[col], mu, t.rows[r][col], t.file, t.lines[r],
                fmt::format("thesis convention (gamma = W/2, E*^2); with W: {:.2f}", mu_w));
      }
    }
  }

  // Tables 3.6 / 3.7: A12 (air), A132 (water), A131 (eq. 3.9), DMT and JKR, +- by eq. 3.8.
  {
    const CsvTable& t = data.published_3_6_3_7;
    const std::size_t cm = t.column("material"), cg = t.column("group"), ce = t.column("environment"),
                      ck = t.column("kind"), cd = t.column("dmt"), cdu = t.column("dmt_u95"),
                      cj = t.column("jkr"), cju = t.column("jkr_u95"), cr = t.column("reference");
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const auto& cells = t.rows[r];
      const std::string table = cells[ce] == "air" ? "3.6" : "3.7";
      const std::string row = cells[cm] + (cells[cg].empty() ? "" : "(" + cells[cg] + ")") + " " +
                              cells[ce] + " " + cells[ck];
      const MeasurementRow* in = find_input(inputs, cells[cm], cells[cg], cells[ce]);
      if (!in) {
        rep.problems.push_back("Table " + table + " row " + row + ": no measurement inputs");
        continue;
      }
      const std::string& kind = cells[ck];
      const bool a131 = kind == "A131";
      if (kind != "A12" && kind != "A132" && !a131) {
        rep.problems.push_back("Table " + table + " row " + row + ": unknown kind '" + kind + "'");
        continue;
      }
      auto dq = request_for(*in, contact::ModelChoice::dmt, options, true);
      if (a131) dq.medium_reference_J = kSi3N4WaterHamaker_J;
      const contact::HamakerResult dmt = contact::estimate_hamaker(dq);
      const contact::PropagatedValue& pv = a131 ? *dmt.combined : dmt.hamaker;
      cmp.add(table, in, kind, row, "dmt", pv.value / kHU, cells[cd], t.file, t.lines[r]);
      cmp.add(table, in, kind, row, "dmt_u95", pv.gum.expanded_uncertainty / kHU, cells[cdu], t.file, t.lines[r]);
      if (!cells[cj].empty() || !cells[cju].empty()) {
        const contact::HamakerResult jkr =
            contact::estimate_hamaker(request_for(*in, contact::ModelChoice::jkr, options, false));
        if (!cells[cj].empty())
          cmp.add(table, in, kind, row, "jkr", jkr.hamaker.value / kHU, cells[cj], t.file, t.lines[r]);
        if (!cells[cju].empty())
          cmp.add(table, in, kind, row, "jkr_u95", jkr.hamaker.gum.expanded_uncertainty / kHU, cells[cju],
                  t.file, t.lines[r]);
      }
      std::optional<double> reference;
      if (!cells[cr].empty()) reference = text::number_cell(cells[cr], t.file, t.lines[r], cr + 1, "reference");
      if (pv.mc) {
        MonteCarloRow mr;
        mr.table = table;
        mr.row = row;
        mr.value = pv.value / kHU;
        mr.u95 = pv.gum.expanded_uncertainty / kHU;
        mr.mc = scaled(*pv.mc, kHU);
        mr.reference = reference;
        rep.monte_carlo.push_back(std::move(mr));
      }
      // Maugis-Dugdale next to DMT for the reference materials with a literature value.
      const bool reference_material = cells[cm] == "mica" || cells[cm] == "silica" || cells[cm] == "calcite";
      if (reference_material && reference && !a131) {
        auto mq = request_for(*in, contact::ModelChoice::maugis_dugdale, options, false);
        const ReferenceMaterial& probe = data.material(data.probe_material);
        const ReferenceMaterial& sample = data.material(cells[cm]);
        mq.elastic = contact::ElasticPair{probe.E_Pa, probe.nu, sample.E_Pa, sample.nu};
        const contact::HamakerResult md = contact::estimate_hamaker(mq);
        MaugisRow m;
        m.row = row;
        m.reference = *reference;
        m.dmt = dmt.hamaker.value / kHU;
        m.dmt_u95 = dmt.hamaker.gum.expanded_uncertainty / kHU;
        m.md = md.hamaker.value / kHU;
        m.md_u95 = md.hamaker.gum.expanded_uncertainty / kHU;
        m.maugis_lambda = md.maugis_lambda.value_or(0.0);
        m.coefficient = md.coefficient;
        m.tabor_thesis = md.tabor.value_or(0.0);
        rep.maugis.push_back(m);
      }
    }
  }

  cmp.judge_sampling_error();
  if (expect_named) {
    const auto& named = named_inconsistencies();
    for (std::size_t i = 0; i < named.size(); ++i) {
      if (!cmp.named_seen[i]) {
        rep.problems.push_back("expected named inconsistency not met: " + named[i].description);
      }
    }
  }
  return rep;
}

namespace {
std::string normalise_key(std::string s) {
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c)) out.push_back(static_cast<char>(std::tolower(c)));
  }
  return out;
}
}  // namespace

std::vector<MeasurementRow> with_pulloff_groups(std::vector<MeasurementRow> rows,
                                                const std::vector<contact::PulloffGroup>& groups,
                                                const std::string& environment,
                                                std::vector<std::string>* unmatched) {
  for (auto& r : rows) {
    if (r.environment != environment) continue;
    const std::string key = normalise_key(r.material + r.group);
    const contact::PulloffGroup* found = nullptr;
    for (const auto& g : groups) {
      std::string gk = normalise_key(g.key);
      const std::string env = normalise_key(environment);
      if (gk.size() > env.size() && gk.compare(gk.size() - env.size(), env.size(), env) == 0)
        gk.resize(gk.size() - env.size());  // "mica air" -> "mica"
      if (gk == key) found = &g;
    }
    // A material split into populations (PC: group A the larger pull-off, B the next).
    const contact::PulloffGroup::Population* pop = nullptr;
    if (!found && !r.group.empty() && r.group.size() == 1 && r.group[0] >= 'A' && r.group[0] <= 'Z') {
      for (const auto& g : groups) {
        std::string gk = normalise_key(g.key);
        const std::string env = normalise_key(environment);
        if (gk.size() > env.size() && gk.compare(gk.size() - env.size(), env.size(), env) == 0)
          gk.resize(gk.size() - env.size());
        if (gk != normalise_key(r.material) || g.populations.size() < 2) continue;
        std::vector<const contact::PulloffGroup::Population*> sorted;
        for (const auto& p : g.populations) sorted.push_back(&p);
        std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) {
          return a->mean_deflection_m > b->mean_deflection_m;
        });
        const std::size_t idx = static_cast<std::size_t>(r.group[0] - 'A');
        if (idx < sorted.size()) {
          found = &g;
          pop = sorted[idx];
        }
      }
    }
    if (!found) {
      if (unmatched) unmatched->push_back(r.label());
      continue;
    }
    r.deflection_m = pop ? pop->mean_deflection_m : found->mean_deflection_m;
    r.deflection_u95_m = pop ? pop->ci95_deflection_m : found->ci95_deflection_m;
    r.curves = pop ? pop->n : found->n;
    if (found->spring_constant_N_per_m) r.spring_constant_N_per_m = *found->spring_constant_N_per_m;
    if (found->tip_radius_m) r.radius_m = *found->tip_radius_m;
  }
  return rows;
}

}  // namespace afm::thesis
