// Contact mechanics: names of models and conventions, and the tabulated Maugis-Dugdale
// pull-off coefficient (built once from the exact solver in afm/contact.hpp).
#include "afm/contact.hpp"

#include <array>
#include <string>

#include <ceres/jet.h>

namespace afm::contact {

std::string_view to_string(Model m) {
  switch (m) {
    case Model::dmt: return "dmt";
    case Model::jkr: return "jkr";
    case Model::maugis_dugdale: return "md";
  }
  return "dmt";
}

std::string_view to_string(TaborConvention c) {
  return c == TaborConvention::thesis ? "thesis" : "work-of-adhesion";
}

std::string_view to_string(Regime r) {
  switch (r) {
    case Regime::dmt: return "DMT";
    case Regime::maugis_dugdale: return "MD";
    case Regime::jkr: return "JKR";
  }
  return "DMT";
}

Model parse_model(std::string_view t) {
  if (t == "dmt" || t == "DMT") return Model::dmt;
  if (t == "jkr" || t == "JKR") return Model::jkr;
  if (t == "md" || t == "MD" || t == "maugis-dugdale") return Model::maugis_dugdale;
  throw InvalidArgument("contact model: expected dmt, jkr or md, found '" + std::string(t) + "'");
}

TaborConvention parse_tabor_convention(std::string_view t) {
  if (t == "thesis") return TaborConvention::thesis;
  if (t == "work-of-adhesion" || t == "textbook" || t == "W") return TaborConvention::work_of_adhesion;
  throw InvalidArgument("Tabor convention: expected thesis or work-of-adhesion, found '" +
                        std::string(t) + "'");
}

namespace {

// Nodes in t = ln(lambda), cubic Hermite with exact slopes (envelope theorem via Jet).
constexpr double kTableLo = -9.210340371976184;  // ln 1e-4
constexpr double kTableHi = 6.907755278982137;   // ln 1e3
constexpr int kTableNodes = 801;

struct MdTable {
  std::array<double, kTableNodes> c{};
  std::array<double, kTableNodes> dc_dt{};
  double h = (kTableHi - kTableLo) / (kTableNodes - 1);
  MdTable() {
    using J = ceres::Jet<double, 1>;
    for (int i = 0; i < kTableNodes; ++i) {
      const double t = kTableLo + h * i;
      const double lambda = std::exp(t);
      const J v = md_pulloff_coefficient(J(lambda, 0));
      c[static_cast<std::size_t>(i)] = v.a;
      dc_dt[static_cast<std::size_t>(i)] = v.v[0] * lambda;  // dc/dt = lambda dc/dlambda
    }
  }
};

const MdTable& md_table() {
  static const MdTable table;  // thread-safe initialisation (C++11 magic statics)
  return table;
}

}  // namespace

double md_pulloff_coefficient_tabulated(double lambda, double* dc_dlambda) {
  if (!(lambda > 0.0) || !std::isfinite(lambda)) {
    throw InvalidArgument("Maugis-Dugdale: lambda = " + std::to_string(lambda) +
                          ". Violated constraint: 0 < lambda < infinity");
  }
  const double t = std::log(lambda);
  if (t < kTableLo || t >= kTableHi) {
    using J = ceres::Jet<double, 1>;
    const J v = md_pulloff_coefficient(J(lambda, 0));
    if (dc_dlambda) *dc_dlambda = v.v[0];
    return v.a;
  }
  const MdTable& tab = md_table();
  const double x = (t - kTableLo) / tab.h;
  std::size_t i = static_cast<std::size_t>(x);
  if (i >= kTableNodes - 1) i = kTableNodes - 2;
  const double u = x - static_cast<double>(i);
  const double h = tab.h;
  const double p0 = tab.c[i], p1 = tab.c[i + 1];
  const double m0 = tab.dc_dt[i] * h, m1 = tab.dc_dt[i + 1] * h;
  const double u2 = u * u, u3 = u2 * u;
  const double value = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 +
                       (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
  if (dc_dlambda) {
    const double dv_du = (6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 +
                         (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1;
    *dc_dlambda = dv_du / h / lambda;
  }
  return value;
}

}  // namespace afm::contact
