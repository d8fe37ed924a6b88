list(APPEND AFM_TOOL_SOURCES
  afm/inspect_cmd.cpp
  afm/convert_cmd.cpp
  afm/friction_cmd.cpp
)
