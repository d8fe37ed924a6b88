# Tests: one executable per area file list (tests/<area>/tests.cmake), one CTest entry each.
find_package(GTest REQUIRED)
include(${CMAKE_CURRENT_SOURCE_DIR}/AfmTest.cmake)

add_library(afm_test_main STATIC support/test_support.cpp support/png_check.cpp)
find_package(ZLIB REQUIRED)
target_include_directories(afm_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(afm_test_main PUBLIC afm::afm GTest::gtest afm_warnings ZLIB::ZLIB)
target_compile_definitions(afm_test_main PUBLIC
  AFM_SHARED_DIR="${AFM_SHARED_DIR}"
  AFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AFM_BINARY_DIR="${PROJECT_BINARY_DIR}")

foreach(area core io contact adhesion friction dem diagnose plot fit cli consumer hostile)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/tests.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${area}/tests.cmake)
  endif()
endforeach()

# Issue 18: the Python package against the CLI's JSON (pytest; skipped when the package
# or pytest is absent, exit 77).
if(AFM_PYTHON_BUILT)
  add_test(NAME test_python
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   ${AFM_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/run_pytest.py
                   ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(test_python PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900
    ENVIRONMENT "AFM_BIN=${PROJECT_BINARY_DIR}/bin/afm;AFM_SOURCE_DIR=${PROJECT_SOURCE_DIR};AFM_SHARED_DIR=${AFM_SHARED_DIR}")
endif()
