afm_add_test(NAME test_dem_forces SOURCES dem/forces_test.cpp LIBS Ceres::ceres)
afm_add_test(NAME test_dem_simulate SOURCES dem/simulate_test.cpp)
