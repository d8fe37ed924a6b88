afm_add_test(NAME test_io_native SOURCES io/native_test.cpp)
