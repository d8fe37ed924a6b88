afm_add_test(NAME test_io_native SOURCES io/native_test.cpp)
afm_add_test(NAME test_io_ibw SOURCES io/ibw_test.cpp SHARED_DATA)
afm_add_test(NAME test_io_nanoscope SOURCES io/nanoscope_test.cpp SHARED_DATA)
afm_add_test(NAME test_io_park SOURCES io/park_test.cpp SHARED_DATA)
