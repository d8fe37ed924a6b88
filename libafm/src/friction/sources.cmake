list(APPEND AFM_SOURCES
  src/friction/stats.cpp
  src/friction/table_io.cpp
  src/friction/setpoint_io.cpp
  src/friction/setpoint.cpp
  src/friction/loop.cpp
  src/friction/load_fit.cpp
  src/friction/tables.cpp
  src/friction/nid_lateral.cpp
)
