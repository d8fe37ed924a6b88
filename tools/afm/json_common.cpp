#include "json_common.hpp"

#include <cmath>
#include <fstream>
#include <iterator>
#include <utility>

#include "afm/error.hpp"
#include "afm/utf8.hpp"

namespace afm::cli {

using io::FileError;

nlohmann::json errors_json(const std::vector<FileError>& errors) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& e : errors) a.push_back({{"file", to_valid_utf8(e.file)}, {"message", to_valid_utf8(e.message)}});
  return a;
}

nlohmann::json summary_json(const stats::Summary& s, const char* mean_key, const char* sd_key, const char* ci_key) {
  nlohmann::json j;
  j[mean_key] = s.n > 0 ? nlohmann::json(s.mean) : nlohmann::json(nullptr);
  j[sd_key] = s.n > 1 ? nlohmann::json(s.sd) : nlohmann::json(nullptr);
  j[ci_key] = s.n > 1 ? nlohmann::json(s.ci95) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json opt(const std::optional<double>& v) {
  if (v && std::isfinite(*v)) return *v;
  return nullptr;
}

nlohmann::json metadata_json(const Metadata& m) {
  nlohmann::json j;
  j["spring_constant_N_per_m"] = opt(m.spring_constant_N_per_m);
  j["deflection_sensitivity_m_per_V"] = opt(m.deflection_sensitivity_m_per_V);
  j["tip_radius_m"] = opt(m.tip_radius_m);
  j["velocity_m_per_s"] = opt(m.velocity_m_per_s);
  if (m.retract_velocity_m_per_s) j["retract_velocity_m_per_s"] = *m.retract_velocity_m_per_s;
  if (m.hamaker_J) j["hamaker_J"] = *m.hamaker_J;
  if (m.cutoff_distance_m) j["cutoff_distance_m"] = *m.cutoff_distance_m;
  if (m.youngs_modulus_Pa) j["youngs_modulus_Pa"] = *m.youngs_modulus_Pa;
  if (m.poisson_ratio) j["poisson_ratio"] = *m.poisson_ratio;
  if (m.probe_youngs_modulus_Pa) j["probe_youngs_modulus_Pa"] = *m.probe_youngs_modulus_Pa;
  if (m.probe_poisson_ratio) j["probe_poisson_ratio"] = *m.probe_poisson_ratio;
  if (m.humidity) j["humidity"] = *m.humidity;
  if (m.ph) j["ph"] = *m.ph;
  if (m.ionic_strength_mol_per_m3) j["ionic_strength_mol_per_m3"] = *m.ionic_strength_mol_per_m3;
  for (auto [k, v] : {std::pair{"probe", &m.probe}, {"sample", &m.sample},
                      {"environment", &m.environment}, {"instrument", &m.instrument},
                      {"software", &m.software}, {"date", &m.date}, {"time", &m.time}}) {
    if (!v->empty()) j[k] = to_valid_utf8(*v);
  }
  if (m.grid) {
    nlohmann::json g;
    g["index"] = m.grid->index;
    if (m.grid->ix) g["ix"] = *m.grid->ix;
    if (m.grid->iy) g["iy"] = *m.grid->iy;
    if (m.grid->nx) g["nx"] = *m.grid->nx;
    if (m.grid->ny) g["ny"] = *m.grid->ny;
    g["x_m"] = opt(m.grid->x_m);
    g["y_m"] = opt(m.grid->y_m);
    j["grid"] = g;
  }
  return j;
}

nlohmann::json read_json_file(const std::string& path, const std::string& what, const std::string& prefix) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(path, {}, "cannot open " + what);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    FileLocation w;
    w.byte_offset = e.byte;
    throw ParseError(path, w, prefix + "not valid JSON (" + e.what() + ")");
  }
}

}  // namespace afm::cli
