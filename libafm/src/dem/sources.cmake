list(APPEND AFM_SOURCES
  src/dem/simulate.cpp
  src/dem/system.cpp
  src/dem/pulloff.cpp
  src/dem/config.cpp
  src/dem/convergence.cpp
)
