afm_add_test(NAME test_plot SOURCES plot/plot_test.cpp)
afm_add_test(NAME test_plot_browser SOURCES plot/browser_test.cpp REQUIRES_PROGRAM chromium)
afm_add_test(NAME test_plot_adhesion SOURCES plot/plot_adhesion_test.cpp LIBS fmt::fmt nlohmann_json::nlohmann_json)
afm_add_test(NAME test_plot_adhesion_real SOURCES plot/plot_adhesion_real_test.cpp SHARED_DATA)
afm_add_test(NAME test_plot_model SOURCES plot/plot_model_test.cpp)
# Issue 21: no clipped or overlapping text in any figure kind (SVG), default size and --width 1600.
afm_add_test(NAME test_plot_text_layout SOURCES plot/text_layout_test.cpp plot/svg_layout.cpp
             REQUIRES_PROGRAM gnuplot LIBS fmt::fmt nlohmann_json::nlohmann_json)
