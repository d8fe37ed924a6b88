afm_add_test(NAME test_plot SOURCES plot/plot_test.cpp)
afm_add_test(NAME test_plot_browser SOURCES plot/browser_test.cpp REQUIRES_PROGRAM chromium)
afm_add_test(NAME test_plot_adhesion SOURCES plot/plot_adhesion_test.cpp LIBS fmt::fmt nlohmann_json::nlohmann_json)
afm_add_test(NAME test_plot_adhesion_real SOURCES plot/plot_adhesion_real_test.cpp SHARED_DATA)
