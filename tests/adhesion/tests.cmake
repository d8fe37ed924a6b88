afm_add_test(NAME test_adhesion_baseline SOURCES adhesion/baseline_test.cpp)
afm_add_test(NAME test_adhesion_pulloff SOURCES adhesion/pulloff_test.cpp)
afm_add_test(NAME test_adhesion_stats SOURCES adhesion/stats_test.cpp)
afm_add_test(NAME test_adhesion_cli SOURCES adhesion/cli_test.cpp SHARED_DATA)
# tests/adhesion/real_test.cpp (contact points on real instrument files against the
# SOURCES.md oracles) is not listed yet: it fails for any format without a registered
# reader. Add when the binary readers are merged:
# afm_add_test(NAME test_adhesion_real SOURCES adhesion/real_test.cpp SHARED_DATA)
