#include "afm/units.hpp"

#include <cmath>
#include <cstdlib>

#include <fast_float/fast_float.h>

#include "afm/error.hpp"
#include "core/text.hpp"

namespace afm::units {

namespace {

struct Symbol {
  std::string_view text;
  double factor;
  Dimension dimension;
};

// Mass is carried in kg, so the gram is 1e-3 kg.
constexpr Symbol kSymbols[] = {
    {"m", 1.0, dim::length},
    {"g", 1e-3, dim::mass},
    {"s", 1.0, dim::time},
    {"A", 1.0, dim::current},
    {"V", 1.0, dim::voltage},
    {"N", 1.0, dim::force},
    {"J", 1.0, dim::energy},
    {"Pa", 1.0, dim::pressure},
    {"Hz", 1.0, dim::frequency},
    {"M", 1000.0, dim::concentration},  // mol/L
    {"mol", 1.0, Dimension{{0, 0, 0, 0, 1, 0}}},
    {"L", 1e-3, Dimension{{3, 0, 0, 0, 0, 0}}},
    {"deg", 3.14159265358979323846 / 180.0, dim::angle},
    {"rad", 1.0, dim::angle},
    {"%", 0.01, dim::none},
    {"1", 1.0, dim::none},
    {"min", 60.0, dim::time},
    {"h", 3600.0, dim::time},
};

struct Prefix {
  std::string_view text;
  double factor;
};
constexpr Prefix kPrefixes[] = {{"p", 1e-12}, {"n", 1e-9}, {"u", 1e-6}, {"\xC2\xB5", 1e-6},
                                {"\xB5", 1e-6}, {"m", 1e-3}, {"c", 1e-2},  {"k", 1e3},
                                {"M", 1e6},   {"G", 1e9},  {"f", 1e-15}, {"a", 1e-18},
                                {"z", 1e-21}};

bool lookup_symbol(std::string_view t, Unit& out) {
  for (const auto& s : kSymbols) {
    if (s.text == t) {
      out = Unit{s.factor, s.dimension};
      return true;
    }
  }
  return false;
}

// One factor, e.g. "nm", "um^2", "s-1" is not supported; "^n" exponents are.
Unit parse_factor(std::string_view tok, std::string_view whole) {
  int power = 1;
  if (auto caret = tok.find('^'); caret != std::string_view::npos) {
    std::string p(tok.substr(caret + 1));
    char* end = nullptr;
    long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v == 0 || v < -6 || v > 6) {
      throw InvalidArgument("unknown unit '" + std::string(whole) + "': bad exponent in '" +
                            std::string(tok) + "'");
    }
    power = static_cast<int>(v);
    tok = tok.substr(0, caret);
  }
  Unit u;
  bool found = lookup_symbol(tok, u);
  if (!found) {
    for (const auto& p : kPrefixes) {
      if (tok.size() > p.text.size() && tok.substr(0, p.text.size()) == p.text) {
        Unit base;
        if (lookup_symbol(tok.substr(p.text.size()), base) && base.dimension != dim::none &&
            base.dimension != dim::angle) {
          u = Unit{p.factor * base.factor, base.dimension};
          found = true;
          break;
        }
      }
    }
  }
  if (!found) {
    throw InvalidArgument("unknown unit '" + std::string(whole) + "' (unit symbol '" +
                          std::string(tok) +
                          "' not known; expected e.g. m, nm, N, nN, V, s, N/m, nm/V, J, Pa)");
  }
  Unit r{std::pow(u.factor, power), {}};
  for (std::size_t i = 0; i < r.dimension.exp.size(); ++i) {
    r.dimension.exp[i] = u.dimension.exp[i] * power;
  }
  return r;
}

using text::trim;

}  // namespace

std::string Dimension::a_name() const {
  const std::string n = name();
  const bool vowel = !n.empty() && std::string_view("aeiou").find(n[0]) != std::string_view::npos;
  return (vowel ? "an " : "a ") + n;
}

std::string Dimension::name() const {
  struct Named {
    Dimension d;
    const char* n;
  };
  static const Named names[] = {
      {dim::none, "dimensionless"},   {dim::length, "length"},
      {dim::mass, "mass"},            {dim::time, "time"},
      {dim::force, "force"},          {dim::energy, "energy"},
      {dim::voltage, "voltage"},      {dim::stiffness, "stiffness (force/length)"},
      {dim::sensitivity, "sensitivity (length/voltage)"},
      {dim::velocity, "velocity"},    {dim::pressure, "pressure"},
      {dim::concentration, "concentration"}, {dim::angle, "angle"},
      {dim::density, "density"},      {dim::frequency, "frequency"},
      {dim::current, "current"}};
  for (const auto& n : names) {
    if (n.d == *this) return n.n;
  }
  std::string s = "[";
  const char* base[] = {"m", "kg", "s", "A", "mol", "rad"};
  for (std::size_t i = 0; i < exp.size(); ++i) {
    if (exp[i] != 0) s += std::string(s.size() > 1 ? " " : "") + base[i] + "^" + std::to_string(exp[i]);
  }
  return s + "]";
}

Unit parse_unit(std::string_view text) {
  const std::string_view whole = trim(text);
  if (whole.empty()) throw InvalidArgument("unknown unit '': empty unit");
  Unit r{1.0, dim::none};
  std::string_view rest = whole;
  bool divide = false;
  while (!rest.empty()) {
    std::size_t cut = rest.find_first_of("/*.");
    // '.' only separates when it is not part of a number (units have none).
    std::string_view tok = trim(rest.substr(0, cut));
    if (tok.empty()) throw InvalidArgument("unknown unit '" + std::string(whole) + "'");
    Unit f = parse_factor(tok, whole);
    for (std::size_t i = 0; i < r.dimension.exp.size(); ++i) {
      r.dimension.exp[i] += divide ? -f.dimension.exp[i] : f.dimension.exp[i];
    }
    r.factor = divide ? r.factor / f.factor : r.factor * f.factor;
    if (cut == std::string_view::npos) break;
    divide = rest[cut] == '/';
    rest = rest.substr(cut + 1);
  }
  return r;
}

double parse_number(std::string_view text, std::string_view what) {
  std::string_view t = trim(text);
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double v = 0.0;
  auto res = fast_float::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size()) {
    throw InvalidArgument(std::string(what) + ": expected a number, found '" +
                          std::string(trim(text)) + "'");
  }
  if (!std::isfinite(v)) {
    throw InvalidArgument(std::string(what) + ": expected a finite number, found '" +
                          std::string(trim(text)) + "'");
  }
  return v;
}

double parse_quantity(std::string_view text, const Dimension& expected, std::string_view what,
                      std::string_view default_unit) {
  std::string_view t = trim(text);
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double v = 0.0;
  auto res = fast_float::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || res.ec != std::errc()) {
    throw InvalidArgument(std::string(what) + ": expected a number with a unit (e.g. " +
                          (expected == dim::stiffness ? "0.485N/m" : "20nm") + "), found '" +
                          std::string(t) + "'");
  }
  if (!std::isfinite(v)) {
    throw InvalidArgument(std::string(what) + ": expected a finite number, found '" +
                          std::string(t) + "'");
  }
  std::string_view unit_text = trim(t.substr(static_cast<std::size_t>(res.ptr - t.data())));
  Unit u;
  if (unit_text.empty()) {
    if (!default_unit.empty()) {
      u = parse_unit(default_unit);
    } else if (expected == dim::none) {
      u = Unit{1.0, dim::none};
    } else {
      throw InvalidArgument(std::string(what) + ": '" + std::string(t) +
                            "' has no unit; expected " + expected.a_name() + " unit");
    }
  } else {
    try {
      u = parse_unit(unit_text);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string(what) + ": " + e.what());
    }
  }
  if (u.dimension != expected) {
    throw InvalidArgument(std::string(what) + ": unit '" + std::string(unit_text) + "' is " +
                          u.dimension.a_name() + " unit; expected " + expected.a_name() +
                          " unit");
  }
  return v * u.factor;
}

}  // namespace afm::units
