// Internal: Java-properties files as JPK writes them (header.properties,
// segment-header.properties, shared-data/header.properties), and the "lcd-info.*"
// references by which JPK archives (file-format-version 2.0) share calibration.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace afm::io::detail {

/// A parsed Java-properties file (java.util.Properties.load semantics): `#`/`!` comment
/// lines, `key=value`, `key:value` or `key value`, backslash line continuations (leading
/// blanks of the next line dropped), escapes `\t \n \r \f \uXXXX` and `\x` -> `x` (so
/// `\:` is `:`). The file is ISO-8859-1; keys and values are returned as UTF-8 (`\u00B5`
/// and a raw 0xB5 byte both become "µ"). A later duplicate key replaces the earlier one.
class JavaProperties {
 public:
  JavaProperties() = default;
  /// Parses `text`. Throws ParseError(file, {entry, line}) on a malformed `\u` escape.
  static JavaProperties parse(std::string_view text, const std::string& file,
                              const std::string& entry);

  const std::string* find(std::string_view key) const;
  bool contains(std::string_view key) const { return find(key) != nullptr; }
  std::size_t size() const { return map_.size(); }
  const std::unordered_map<std::string, std::string>& entries() const { return map_; }
  void set(std::string key, std::string value) { map_[std::move(key)] = std::move(value); }

 private:
  std::unordered_map<std::string, std::string> map_;
};

/// A header seen through its `*` references into the shared header. JPK writes
/// `channel.height.lcd-info.*=0` to mean "every key `channel.height.X` not given here is
/// `lcd-info.0.X` of shared-data/header.properties"; likewise
/// `force-segment-header.force-segment-header-info.*=1` maps `force-segment-header.X`
/// to `force-segment-header-info.1.X`. In general `P.G.*=N` maps `P.X` to `G.N.X`.
class PropertyView {
 public:
  PropertyView() = default;
  /// `shared` may be null (old archives without shared-data); both must outlive the view.
  PropertyView(const JavaProperties* local, const JavaProperties* shared);

  /// The value of `key`: the local value, else the shared one through a reference.
  const std::string* find(std::string_view key) const;
  /// The first of several spellings of a key that is present.
  const std::string* find_any(std::initializer_list<std::string_view> keys) const;

  /// Parses the value as a double (Java spelling: "1.0E-4", "NaN", "Infinity");
  /// nullopt when absent or not a number.
  std::optional<double> number(std::string_view key) const;
  /// Parses the value as a non-negative integer; nullopt when absent or not one.
  std::optional<long long> integer(std::string_view key) const;
  /// The value, or "" when absent.
  std::string text(std::string_view key) const;

  const JavaProperties* local() const { return local_; }
  const JavaProperties* shared() const { return shared_; }

 private:
  const JavaProperties* local_ = nullptr;
  const JavaProperties* shared_ = nullptr;
  /// local prefix ("channel.height.") -> shared prefixes ("lcd-info.0."), in key order.
  std::unordered_map<std::string, std::vector<std::string>> refs_;
};

/// Parses a Java double ("1.0E-4", "-0.0", "NaN", "Infinity", "-Infinity"); the whole
/// text must be the number.
std::optional<double> parse_java_double(std::string_view text);

}  // namespace afm::io::detail
