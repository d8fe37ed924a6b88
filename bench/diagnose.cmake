# Hidden-effect evaluation of the diagnosis (issue 8 "Done when") and its speed: a
# program printing a table (detection rate, false positives, s per curve and the ratio to
# one base simulation measured in the same run).
add_executable(diagnose_eval ${CMAKE_CURRENT_SOURCE_DIR}/diagnose_eval.cpp)
target_link_libraries(diagnose_eval PRIVATE benchmark::benchmark afm::afm afm_warnings fmt::fmt)
target_include_directories(diagnose_eval PRIVATE ${PROJECT_SOURCE_DIR}/libafm/src)
set_target_properties(diagnose_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
