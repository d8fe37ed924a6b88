// Helpers shared by the reader tests of tests/io: a file's bytes, and the message of the
// ParseError a read raises.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "afm/error.hpp"
#include "afm/io.hpp"

namespace afm::test {

/// The whole file as bytes (empty when it cannot be opened).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// what() of the ParseError that reading every curve of `p` throws, or "(no ParseError)".
inline std::string parse_error_of(const std::filesystem::path& p, const io::ReadOptions& o = {}) {
  try {
    (void)io::read_all(p, o);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "(no ParseError)";
}

}  // namespace afm::test
