list(APPEND AFM_TOOL_SOURCES
  afm/inspect_cmd.cpp
  afm/convert_cmd.cpp
  afm/pulloff_cmd.cpp
)
