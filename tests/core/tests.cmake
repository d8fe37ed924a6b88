afm_add_test(NAME test_core SOURCES core/units_test.cpp core/curve_test.cpp core/utf8_test.cpp)
# No library function over 160 lines outside diagnose/ (issue 20), measured with Universal
# Ctags by scripts/long_functions.sh; skipped (77) where ctags is not installed.
add_test(NAME test_long_functions COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/long_functions.sh)
set_tests_properties(test_long_functions PROPERTIES SKIP_RETURN_CODE 77)
