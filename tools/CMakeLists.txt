# The JSON of the tool's results (writer and reader), shared with the Python package.
add_library(afm_json STATIC afm/json_common.cpp afm/pulloff_json.cpp)
set_target_properties(afm_json PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(afm_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/afm)
target_link_libraries(afm_json PUBLIC afm::afm nlohmann_json::nlohmann_json PRIVATE afm_warnings fmt::fmt)

# The afm command-line tool: one subcommand per file, listed in afm/commands.cmake.
set(AFM_TOOL_SOURCES afm/main.cpp afm/cli_common.cpp afm/output.cpp afm/option_ranges.cpp)
include(${CMAKE_CURRENT_SOURCE_DIR}/afm/commands.cmake)
add_executable(afm_tool ${AFM_TOOL_SOURCES})
set_target_properties(afm_tool PROPERTIES OUTPUT_NAME afm
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_include_directories(afm_tool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/afm)
target_link_libraries(afm_tool PRIVATE afm_json afm::afm afm_warnings CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json)
target_compile_definitions(afm_tool PRIVATE AFM_VERSION="${PROJECT_VERSION}")
install(TARGETS afm_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
add_subdirectory(gen_campaign)
set(AFM_PYTHON_BUILT OFF CACHE INTERNAL "")
if(AFM_PYTHON AND NOT AFM_SANITIZE)
  add_subdirectory(python)
endif()
