// Duplicate curves in a batch: the same bytes given twice, or the same curve reached
// through two files (an Asylum force map exported point by point opens the whole row from
// each point file). A curve is identified by a 128-bit hash of its data and calibration;
// the batch keeps the first occurrence in input order and names both paths in a warning.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "afm/curve.hpp"

namespace afm {

/// 128-bit identity of a curve: every segment's kind, z, deflection (with its unit), time
/// and measured height, plus spring constant and sensitivity. Two curves with the same
/// identity give the same analysis.
struct CurveId {
  std::uint64_t a = 0, b = 0;
  auto operator<=>(const CurveId&) const = default;
};
CurveId curve_id(const ForceCurve& c);

/// Which thread analyses a curve first: claim() is true once per identity, so each
/// distinct curve is analysed once however many files reach it. Thread-safe.
class CurveClaims {
 public:
  bool claim(const CurveId& id);

 private:
  std::mutex mu_;
  std::map<CurveId, bool> seen_;
};

/// A curve dropped as a duplicate: where it was and the kept occurrence it repeats.
struct Duplicate {
  std::string file;
  std::size_t index = 0;
  std::string same_as_file;
  std::size_t same_as_index = 0;
};

/// First occurrences of curves read in input order by one thread (`afm plot pulloff`,
/// `afm report`; `afm pulloff` reads with many threads and uses CurveClaims). seen()
/// returns the Duplicate when an earlier curve had the same identity, else records this
/// one and returns nothing.
class FirstOccurrences {
 public:
  std::optional<Duplicate> seen(const ForceCurve& c, const std::string& file, std::size_t index);

 private:
  std::map<CurveId, std::pair<std::string, std::size_t>> first_;
};

/// One warning line per (file, earlier file) pair, naming both paths: "F2: curve 3 is the
/// same curve as curve 0 of F1 ..." or "F2: its 20 curves are the same curves as curves of
/// F1 ...".
std::vector<std::string> duplicate_warnings(const std::vector<Duplicate>& dups);

}  // namespace afm
