list(APPEND AFM_TOOL_SOURCES
  afm/inspect_cmd.cpp
  afm/convert_cmd.cpp
  afm/plot_cmd.cpp
  afm/report_cmd.cpp
  afm/diagnose_cmd.cpp
  afm/dem_cmd.cpp
  afm/simulate_cmd.cpp
)
