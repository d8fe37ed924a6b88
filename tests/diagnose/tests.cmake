afm_add_test(NAME test_diagnose SOURCES diagnose/diagnose_test.cpp)
