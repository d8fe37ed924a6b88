# The files of shared/data/hostile through the CLI (exit codes, named places, valid JSON,
# peak memory of the child), tests/hostile/hostile_test.cpp.
afm_add_test(NAME test_hostile SOURCES hostile/hostile_test.cpp SHARED_DATA LIBS nlohmann_json::nlohmann_json)
if(TARGET afm_tool)
  add_dependencies(test_hostile afm_tool)
endif()
# libafm.so imports no fork() (nor system/popen, which fork): tests/hostile/no_fork.cmake.
add_test(NAME test_library_has_no_fork
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:afm> -P ${PROJECT_SOURCE_DIR}/tests/hostile/no_fork.cmake)
