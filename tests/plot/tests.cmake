afm_add_test(NAME test_plot SOURCES plot/plot_test.cpp)
afm_add_test(NAME test_plot_browser SOURCES plot/browser_test.cpp REQUIRES_PROGRAM chromium)
afm_add_test(NAME test_plot_model SOURCES plot/plot_model_test.cpp)
