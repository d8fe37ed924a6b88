afm_add_test(NAME test_dem_forces SOURCES dem/forces_test.cpp LIBS Ceres::ceres)
afm_add_test(NAME test_dem_simulate SOURCES dem/simulate_test.cpp)
afm_add_test(NAME test_dem_system SOURCES dem/system_test.cpp)
afm_add_test(NAME test_dem_pulloff SOURCES dem/pulloff_test.cpp SHARED_DATA)
