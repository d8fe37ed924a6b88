#include "afm/curve_identity.hpp"

#include <cstring>

#include <fmt/format.h>

namespace afm {

namespace {

// Two independent 64-bit streams over the same words: FNV-1a on the bytes and a
// multiply-xorshift (the splitmix64 finaliser, Steele et al. 2014) on whole words. A false
// match needs both to collide.
class Hasher {
 public:
  void word(std::uint64_t w) {
    for (int i = 0; i < 8; ++i) {
      a_ ^= (w >> (8 * i)) & 0xffu;
      a_ *= 0x100000001b3ULL;
    }
    std::uint64_t z = b_ + w + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    b_ = z ^ (z >> 31);
  }
  void number(double v) {
    std::uint64_t w = 0;
    std::memcpy(&w, &v, sizeof w);
    word(w);
  }
  void values(const std::vector<double>& v) {
    word(v.size());
    for (double x : v) number(x);
  }
  CurveId id() const { return {a_, b_}; }

 private:
  std::uint64_t a_ = 0xcbf29ce484222325ULL, b_ = 0x243f6a8885a308d3ULL;
};

}  // namespace

CurveId curve_id(const ForceCurve& c) {
  Hasher h;
  h.word(c.segments.size());
  for (const auto& s : c.segments) {
    h.word(static_cast<std::uint64_t>(s.kind));
    h.word(static_cast<std::uint64_t>(s.deflection_unit));
    h.values(s.z_m);
    h.values(s.deflection);
    h.values(s.time_s);
    h.values(s.height_measured_m);
  }
  h.number(c.meta.spring_constant_N_per_m.value_or(-1.0));
  h.number(c.meta.deflection_sensitivity_m_per_V.value_or(-1.0));
  return h.id();
}

bool CurveClaims::claim(const CurveId& id) {
  std::lock_guard lock(mu_);
  return seen_.emplace(id, true).second;
}

std::optional<Duplicate> FirstOccurrences::seen(const ForceCurve& c, const std::string& file,
                                                std::size_t index) {
  auto [it, fresh] = first_.try_emplace(curve_id(c), file, index);
  if (fresh) return std::nullopt;
  return Duplicate{file, index, it->second.first, it->second.second};
}

std::vector<std::string> duplicate_warnings(const std::vector<Duplicate>& dups) {
  struct Pair {
    std::vector<const Duplicate*> items;
  };
  std::vector<std::pair<std::string, std::string>> order;
  std::map<std::pair<std::string, std::string>, Pair> by_pair;
  for (const auto& d : dups) {
    auto key = std::make_pair(d.file, d.same_as_file);
    auto [it, fresh] = by_pair.try_emplace(key);
    if (fresh) order.push_back(key);
    it->second.items.push_back(&d);
  }
  std::vector<std::string> out;
  for (const auto& key : order) {
    const auto& items = by_pair[key].items;
    const bool same_file = key.first == key.second;
    const std::string other = same_file ? std::string("an earlier curve of the same file") : key.second;
    if (items.size() == 1) {
      const Duplicate& d = *items.front();
      out.push_back(fmt::format(
          "{}: curve {} is the same curve (same data and calibration) as curve {} of {}; analysed once",
          d.file, d.index, d.same_as_index, same_file ? std::string("the same file") : d.same_as_file));
    } else {
      out.push_back(fmt::format(
          "{}: {} curves are the same curves (same data and calibration) as curves of {}; each analysed once",
          key.first, items.size(), other));
    }
  }
  return out;
}

}  // namespace afm
