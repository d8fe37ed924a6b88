// JSON helpers for the end-to-end tests (header-only: only the tests that include it need
// nlohmann_json).
#pragma once

#include <exception>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace afm::test {

/// The command's standard output parsed as JSON; a test failure (with the output) and an
/// empty value when it is not JSON.
inline nlohmann::json json_of(const CommandResult& r) {
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not JSON: " << e.what() << "\n" << r.out << r.err;
    return {};
  }
}

}  // namespace afm::test
