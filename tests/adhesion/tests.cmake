afm_add_test(NAME test_adhesion_baseline SOURCES adhesion/baseline_test.cpp)
afm_add_test(NAME test_adhesion_pulloff SOURCES adhesion/pulloff_test.cpp)
afm_add_test(NAME test_adhesion_stats SOURCES adhesion/stats_test.cpp)
afm_add_test(NAME test_adhesion_cli SOURCES adhesion/cli_test.cpp SHARED_DATA LIBS fmt::fmt)
# Contact points and pull-off on real instrument files (SOURCES.md oracles).
afm_add_test(NAME test_adhesion_real SOURCES adhesion/real_test.cpp SHARED_DATA)
# Issue 15: the curves real analyses got wrong (SOURCES.md oracles), one test per file/item.
afm_add_test(NAME test_adhesion_real_oracles SOURCES adhesion/real_oracles_test.cpp SHARED_DATA)
# The real-data table in docs/adhesion.md, regenerated and compared (exit 77 = skipped
# without ../shared; a failure under CI=true).
find_program(AFM_PYTHON3 python3)
if(AFM_PYTHON3)
  add_test(NAME test_adhesion_real_table
           COMMAND ${AFM_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/real_table.py --check
                   --afm ${PROJECT_BINARY_DIR}/bin/afm --shared ${AFM_SHARED_DIR}
                   --doc ${PROJECT_SOURCE_DIR}/docs/adhesion.md)
  set_tests_properties(test_adhesion_real_table PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
# Issue 18 item 1: the campaign API of the library (afm/campaign.hpp) on the shipped thesis
# campaign, and on real files (duplicates through two files, mixed cantilevers).
afm_add_test(NAME test_adhesion_campaign SOURCES adhesion/campaign_test.cpp LIBS nlohmann_json::nlohmann_json)
afm_add_test(NAME test_adhesion_campaign_real SOURCES adhesion/campaign_real_test.cpp SHARED_DATA)
