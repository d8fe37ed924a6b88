list(APPEND AFM_SOURCES src/core/error.cpp src/core/units.cpp src/core/curve.cpp src/core/utf8.cpp src/core/process.cpp src/core/curve_identity.cpp src/core/text.cpp src/core/t_quantile.cpp)
