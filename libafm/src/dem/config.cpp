// Pull-off scenario from a TOML file or from a measured curve's metadata (afm/dem.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"
#include "afm/units.hpp"

namespace afm::dem {

namespace {

FileLocation where(const toml::source_region& r, const std::string& key) {
  FileLocation l;
  l.line = r.begin.line;
  l.column = r.begin.column;
  l.entry = key;
  return l;
}

}  // namespace

PulloffScenario read_pulloff_scenario(const std::string& file, PulloffScenario s) {
  toml::table tbl;
  try {
    tbl = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw ParseError(file, where(e.source(), ""), std::string("TOML: ") + std::string(e.description()));
  }
  namespace d = units::dim;
  using Setter = std::function<void(const toml::node&, const std::string&)>;
  auto quantity = [&](double& target, const units::Dimension& dim, const char* default_unit) -> Setter {
    return [&target, dim, default_unit, &file](const toml::node& n, const std::string& key) {
      if (auto v = n.value<double>()) {
        target = *v;
      } else if (auto str = n.value<std::string>()) {
        try {
          target = units::parse_quantity(*str, dim, key, default_unit);
        } catch (const InvalidArgument& e) {
          throw ParseError(file, where(n.source(), key), e.what());
        }
      } else {
        throw ParseError(file, where(n.source(), key),
                         fmt::format("{}: expected a number (SI) or a string with a unit, found a {}", key,
                                     toml::impl::node_type_friendly_names[static_cast<int>(n.type())]));
      }
      if (!std::isfinite(target)) throw ParseError(file, where(n.source(), key), key + ": not a finite number");
    };
  };
  auto text = [&](std::string& target) -> Setter {
    return [&target, &file](const toml::node& n, const std::string& key) {
      auto v = n.value<std::string>();
      if (!v) throw ParseError(file, where(n.source(), key), key + ": expected a string");
      target = *v;
    };
  };
  auto flag = [&](bool& target) -> Setter {
    return [&target, &file](const toml::node& n, const std::string& key) {
      auto v = n.value<bool>();
      if (!v) throw ParseError(file, where(n.source(), key), key + ": expected true or false");
      target = *v;
    };
  };
  const units::Dimension none = d::none;
  std::map<std::string, Setter> keys{
      {"particle_diameter", quantity(s.particle_diameter_m, d::length, "m")},
      {"particle_density", quantity(s.particle_density_kg_per_m3, d::density, "")},
      {"time_step", quantity(s.time_step_s, d::time, "s")},
      {"speed", quantity(s.speed_m_per_s, d::velocity, "m/s")},
      {"cantilever_stiffness", quantity(s.cantilever_stiffness_N_per_m, d::stiffness, "N/m")},
      {"piezo_tip_stiffness", quantity(s.piezo_tip_stiffness_N_per_m, d::stiffness, "N/m")},
      {"hamaker_tip_sample", quantity(s.hamaker_tip_sample_J, d::energy, "J")},
      {"hamaker_model", quantity(s.hamaker_model_J, d::energy, "J")},
      {"inner_cutoff", quantity(s.inner_cutoff_m, d::length, "m")},
      {"outer_cutoff", quantity(s.outer_cutoff_m, d::length, "m")},
      {"asperity_fraction", quantity(s.asperity_fraction, none, "")},
      {"restitution_tip_wall", quantity(s.restitution_tip_wall, none, "")},
      {"restitution_model", quantity(s.restitution_model, none, "")},
      {"spring_damping_ratio", quantity(s.spring_damping_ratio, none, "")},
      {"tip_wall_stiffness", quantity(s.tip_wall_stiffness_N_per_m, d::stiffness, "N/m")},
      {"start_gap", quantity(s.start_gap_m, d::length, "m")},
      {"press_travel", quantity(s.press_travel_m, d::length, "m")},
      {"retract_beyond", quantity(s.retract_beyond_m, d::length, "m")},
      {"output_spacing", quantity(s.output_spacing_m, d::length, "m")},
      {"gravity", flag(s.gravity)},
      {"probe", text(s.probe)},
      {"sample", text(s.sample)},
      {"environment", text(s.environment)},
  };
  std::string model, roughness;
  keys["model"] = text(model);
  keys["roughness_model"] = text(roughness);
  // Keys may sit at the top level or in a [pulloff] table.
  const toml::table* root = &tbl;
  if (auto* t = tbl["pulloff"].as_table()) root = t;
  for (const auto& [k, node] : *root) {
    const std::string key(k.str());
    if (root == &tbl && key == "pulloff") continue;
    auto it = keys.find(key);
    if (it == keys.end()) {
      std::string known;
      for (const auto& kv : keys) known += (known.empty() ? "" : ", ") + kv.first;
      throw ParseError(file, where(node.source(), key), fmt::format("unknown key \"{}\"; expected one of: {}", key, known));
    }
    it->second(node, key);
  }
  if (!model.empty()) {
    if (model == "three_particle")
      s.model = CantileverModel::three_particle;
    else if (model == "ideal_spring")
      s.model = CantileverModel::ideal_spring;
    else
      throw ParseError(file, where((*root)["model"].node()->source(), "model"),
                       "model: expected \"three_particle\" or \"ideal_spring\", found \"" + model + "\"");
  }
  if (!roughness.empty()) {
    if (roughness == "asperity_bracket")
      s.radius_fraction_model = false;
    else if (roughness == "radius_fraction")
      s.radius_fraction_model = true;
    else if (roughness == "smooth")
      s.asperity_fraction = 0;
    else
      throw ParseError(file, where((*root)["roughness_model"].node()->source(), "roughness_model"),
                       "roughness_model: expected \"asperity_bracket\", \"radius_fraction\" or \"smooth\", found \"" +
                           roughness + "\"");
  }
  try {
    s.validate();
  } catch (const InvalidArgument& e) {
    throw ParseError(file, FileLocation{}, e.what());
  }
  return s;
}

PulloffScenario scenario_from_curve(const ForceCurve& c, PulloffScenario s) {
  const Metadata& m = c.meta;
  if (!m.spring_constant_N_per_m) throw MissingMetadata("spring constant", "--spring-constant", m.source_file);
  if (!m.tip_radius_m) throw MissingMetadata("tip radius", "--tip-radius", m.source_file);
  if (!m.hamaker_J) throw MissingMetadata("Hamaker constant (the curve has no hamaker key)", "--hamaker, e.g. --hamaker 15e-20J", m.source_file);
  s.cantilever_stiffness_N_per_m = *m.spring_constant_N_per_m;
  s.particle_diameter_m = 2.0 * *m.tip_radius_m;
  s.hamaker_tip_sample_J = *m.hamaker_J;
  if (m.cutoff_distance_m) s.inner_cutoff_m = *m.cutoff_distance_m;
  if (m.velocity_m_per_s) s.speed_m_per_s = *m.velocity_m_per_s;
  if (!m.probe.empty()) s.probe = m.probe;
  if (!m.sample.empty()) s.sample = m.sample;
  if (!m.environment.empty()) s.environment = m.environment;
  // The glue must stay ten times the tip-sample Hamaker constant (the thesis ratio).
  s.hamaker_model_J = std::max(s.hamaker_model_J, 10.0 * s.hamaker_tip_sample_J);
  const Segment* app = c.find(SegmentKind::approach);
  const Segment* ret = c.find(SegmentKind::retract);
  if (app && app->size() >= 3) {
    const auto d = c.deflection_m(*c.index_of(SegmentKind::approach));
    const auto [zlo, zhi] = std::minmax_element(app->z_m.begin(), app->z_m.end());
    const auto imin = std::size_t(std::min_element(d.begin(), d.end()) - d.begin());
    const double z_contact = app->z_m[imin];
    s.start_gap_m = std::max(0.0, z_contact - *zlo);
    s.press_travel_m = std::max(0.0, *zhi - z_contact);
    if (ret && !ret->empty()) {
      const double zr = *std::min_element(ret->z_m.begin(), ret->z_m.end());
      s.retract_beyond_m = std::max(0.0, *zlo - zr);
      // The retract must still pass the predicted snap-off.
      const double needed = 1.3 * s.predicted_pulloff_force() / s.chain_stiffness() + 5e-9;
      if (s.retract_beyond_m + s.start_gap_m < needed) s.retract_beyond_m = 0;  // automatic
    }
  }
  s.validate();
  return s;
}

}  // namespace afm::dem
