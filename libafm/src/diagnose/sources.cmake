list(APPEND AFM_SOURCES src/diagnose/diagnose.cpp)
list(APPEND AFM_SOURCES src/diagnose/dem_check.cpp)
