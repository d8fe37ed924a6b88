afm_add_test(NAME test_adhesion_baseline SOURCES adhesion/baseline_test.cpp)
afm_add_test(NAME test_adhesion_pulloff SOURCES adhesion/pulloff_test.cpp)
afm_add_test(NAME test_adhesion_stats SOURCES adhesion/stats_test.cpp)
afm_add_test(NAME test_adhesion_cli SOURCES adhesion/cli_test.cpp SHARED_DATA LIBS fmt::fmt)
# Contact points and pull-off on real instrument files (SOURCES.md oracles).
afm_add_test(NAME test_adhesion_real SOURCES adhesion/real_test.cpp SHARED_DATA)
