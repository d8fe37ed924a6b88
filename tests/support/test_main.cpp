// GoogleTest main for every libafm test executable. Executables built with
// AFM_TEST_NEEDS_SHARED read ../shared (thesis tables, real instrument files): where it is
// absent, as on a user's fresh clone, they exit 77 so that CTest reports them skipped.
// Under CI (CI=true) a missing ../shared is an error: there it must always be present.
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>

#include "test_support.hpp"

int main(int argc, char** argv) {
#ifdef AFM_TEST_NEEDS_SHARED
  const auto dir = afm::test::shared_dir();
  if (!std::filesystem::is_directory(dir / "data")) {
    const char* ci = std::getenv("CI");
    if (ci != nullptr && std::string(ci) == "true") {
      std::cerr << "shared data folder not found at " << dir << " (required under CI)\n";
      return 1;
    }
    std::cout << "SKIPPED: shared data folder not found at " << dir << "\n";
    return 77;
  }
#endif
#ifdef AFM_TEST_REQUIRES_PROGRAM
  if (afm::test::find_program(AFM_TEST_REQUIRES_PROGRAM).empty()) {
    std::cout << "SKIPPED: " << AFM_TEST_REQUIRES_PROGRAM << " is not installed "
              << "(scripts/setup.sh --test installs it)\n";
    return 77;
  }
#endif
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
