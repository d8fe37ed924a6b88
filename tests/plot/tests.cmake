afm_add_test(NAME test_plot SOURCES plot/plot_test.cpp)
