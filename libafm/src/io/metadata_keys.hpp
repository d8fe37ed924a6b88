// Internal: the one table of libafm's numeric metadata keys (docs/formats.md, "native" and
// "jpk-text writer"). The native reader and writer use it for `# key: value unit` lines;
// the jpk-text writer writes the keys JPK has no field for as `# libafm.<key>: <SI value>`
// and the jpk-text reader maps those back through the same table.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>

#include "afm/curve.hpp"
#include "afm/units.hpp"

namespace afm::io::detail {

/// What a metadata value must satisfy.
enum class KeyCheck { any, positive, fraction };

struct QuantityKey {
  std::string_view key;                       ///< native key; `libafm.<key>` in jpk-text
  std::optional<double> Metadata::*member;    ///< where it lives, SI
  units::Dimension dimension;
  KeyCheck check;
  double native_unit;                         ///< SI value of one native display unit
  std::string_view native_unit_text;          ///< written after the value ("" if none)
  std::string_view default_unit;              ///< native: unit of a bare number ("" = none)
  std::string_view si_unit;                   ///< the SI unit of jpk-text's bare values
  bool jpk_field;                             ///< JPK has its own field (not libafm.*)
};

namespace qk {
namespace d = units::dim;
inline constexpr std::array<QuantityKey, 15> kQuantityKeys = {{
    {"spring_constant", &Metadata::spring_constant_N_per_m, d::stiffness, KeyCheck::positive, 1.0, "N/m", "", "N/m", true},
    {"deflection_sensitivity", &Metadata::deflection_sensitivity_m_per_V, d::sensitivity, KeyCheck::positive, 1e-9, "nm/V", "", "m/V", true},
    {"tip_radius", &Metadata::tip_radius_m, d::length, KeyCheck::positive, 1e-9, "nm", "", "m", false},
    {"velocity", &Metadata::velocity_m_per_s, d::velocity, KeyCheck::positive, 1e-6, "um/s", "", "m/s", true},
    {"retract_velocity", &Metadata::retract_velocity_m_per_s, d::velocity, KeyCheck::positive, 1e-6, "um/s", "", "m/s", true},
    {"hamaker", &Metadata::hamaker_J, d::energy, KeyCheck::positive, 1.0, "J", "", "J", false},
    {"cutoff_distance", &Metadata::cutoff_distance_m, d::length, KeyCheck::positive, 1e-9, "nm", "", "m", false},
    {"youngs_modulus", &Metadata::youngs_modulus_Pa, d::pressure, KeyCheck::positive, 1e9, "GPa", "", "Pa", false},
    {"poisson_ratio", &Metadata::poisson_ratio, d::none, KeyCheck::any, 1.0, "", "", "", false},
    {"probe_youngs_modulus", &Metadata::probe_youngs_modulus_Pa, d::pressure, KeyCheck::positive, 1e9, "GPa", "", "Pa", false},
    {"probe_poisson_ratio", &Metadata::probe_poisson_ratio, d::none, KeyCheck::any, 1.0, "", "", "", false},
    {"humidity", &Metadata::humidity, d::none, KeyCheck::fraction, 1.0, "", "", "", false},
    {"ph", &Metadata::ph, d::none, KeyCheck::any, 1.0, "", "", "", false},
    {"ionic_strength", &Metadata::ionic_strength_mol_per_m3, d::concentration, KeyCheck::any, 1000.0, "M", "M", "mol/m^3", false},
    // The native reader's alias of deflection_sensitivity (read, never written).
    {"sensitivity", &Metadata::deflection_sensitivity_m_per_V, d::sensitivity, KeyCheck::positive, 1e-9, "nm/V", "", "m/V", true},
}};
}  // namespace qk

/// The text keys, in the native writer's order. jpk_field: JPK has its own field (the
/// jpk-text writer writes `time` as libafm.time only when the date line cannot carry it).
struct TextKey {
  std::string_view key;
  std::string Metadata::*member;
  bool jpk_field;
};

inline constexpr std::array<TextKey, 7> kTextKeys = {{
    {"probe", &Metadata::probe, true},
    {"sample", &Metadata::sample, false},
    {"environment", &Metadata::environment, false},
    {"instrument", &Metadata::instrument, true},
    {"software", &Metadata::software, true},
    {"date", &Metadata::date, true},
    {"time", &Metadata::time, true},
}};

inline const TextKey* find_text_key(std::string_view key) {
  for (const auto& k : kTextKeys)
    if (k.key == key) return &k;
  return nullptr;
}

/// The entries that are written, in the native writer's order (all but the alias).
inline constexpr std::size_t kWrittenQuantityKeys = 14;

inline const QuantityKey* find_quantity_key(std::string_view key) {
  for (const auto& k : qk::kQuantityKeys)
    if (k.key == key) return &k;
  return nullptr;
}

/// Empty when `v` satisfies the key's check, else what was expected ("a positive value").
inline std::string_view check_failure(const QuantityKey& k, double v) {
  switch (k.check) {
    case KeyCheck::positive: return v > 0.0 ? std::string_view() : "a positive value";
    case KeyCheck::fraction:
      return v >= 0.0 && v <= 1.0 ? std::string_view() : "a relative humidity in 0..1 or 0..100 %";
    case KeyCheck::any: break;
  }
  return {};
}

/// A force-map index as written (integer, 0 <= v <= 1e9).
inline bool is_grid_index(double v) { return v >= 0.0 && v <= 1e9 && v == std::floor(v); }

}  // namespace afm::io::detail
