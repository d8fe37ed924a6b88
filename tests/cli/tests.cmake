# CLI end-to-end tests: they run the built afm tool (AFM_BIN), so they depend on it.
afm_add_test(NAME test_cli_bad_input SOURCES cli/bad_input_test.cpp)
afm_add_test(NAME test_cli_inspect SOURCES cli/inspect_test.cpp SHARED_DATA LIBS nlohmann_json::nlohmann_json)
afm_add_test(NAME test_cli_convert SOURCES cli/convert_test.cpp SHARED_DATA LIBS PkgConfig::LIBZIP)
afm_add_test(NAME test_cli_output SOURCES cli/output_test.cpp)
afm_add_test(NAME test_cli_options SOURCES cli/options_test.cpp)
if(TARGET afm_tool)
  add_dependencies(test_cli_output afm_tool)
  add_dependencies(test_cli_options afm_tool)
  add_dependencies(test_cli_bad_input afm_tool)
  add_dependencies(test_cli_inspect afm_tool)
  add_dependencies(test_cli_convert afm_tool)
endif()
# Issue 15 items 5, 8, 10 on real files: duplicates, mixed spring constants, z channel.
afm_add_test(NAME test_cli_real_misc SOURCES cli/real_misc_test.cpp SHARED_DATA LIBS nlohmann_json::nlohmann_json)
if(TARGET afm_tool)
  add_dependencies(test_cli_real_misc afm_tool)
endif()
# Issue 16 item 2: file names that are not valid UTF-8 reach JSON, messages and HTML with U+FFFD.
afm_add_test(NAME test_cli_utf8_names SOURCES cli/utf8_names_test.cpp LIBS nlohmann_json::nlohmann_json)
# Issue 21: every --help ends with worked examples on the shipped data, and each one runs.
afm_add_test(NAME test_cli_help_examples SOURCES cli/help_examples_test.cpp REQUIRES_PROGRAM gnuplot)
# Issue 21: progress with an ETA on a terminal (a pseudo-terminal from script(1)), none with -q or to a file.
afm_add_test(NAME test_cli_progress SOURCES cli/progress_test.cpp REQUIRES_PROGRAM script)
# Issue 21: the README's options and units table is the one the CLI's --help texts give.
afm_add_test(NAME test_cli_options_table SOURCES cli/options_table_test.cpp)
# Issue 21: docs/walkthrough.md, a new user's path, runs without one confusing message.
afm_add_test(NAME test_cli_walkthrough SOURCES cli/walkthrough_test.cpp SHARED_DATA REQUIRES_PROGRAM gnuplot)
