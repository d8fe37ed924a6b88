list(APPEND AFM_SOURCES src/diagnose/diagnose.cpp)
