list(APPEND AFM_TOOL_SOURCES
  afm/inspect_cmd.cpp
  afm/convert_cmd.cpp
  afm/plot_cmd.cpp
  afm/plot_common.cpp
  afm/plot_model_cmd.cpp
  afm/report_cmd.cpp
  afm/report_fit.cpp
  afm/pulloff_cmd.cpp
  afm/fit_cmd.cpp
  afm/fit_cli.cpp
  afm/from_fit.cpp
  afm/dem_cmd.cpp
  afm/simulate_cmd.cpp
  afm/hamaker_cmd.cpp
  afm/tabor_cmd.cpp
  afm/asperity_cmd.cpp
  afm/tip_radius_cmd.cpp
  afm/table_cmd.cpp
  afm/reproduce_cmd.cpp
  afm/friction_cmd.cpp
  afm/friction_setpoint_cmd.cpp
  afm/friction_loop_cmd.cpp
  afm/friction_wedge_cmd.cpp
  afm/friction_load_cmd.cpp
  afm/friction_macro_cmd.cpp
  afm/friction_compare_cmd.cpp
  afm/friction_table_cmd.cpp
  afm/friction_generate_cmd.cpp
  afm/diagnose_cmd.cpp
  afm/examples.cpp
  afm/progress.cpp
)
# afm reproduce thesis finds data/thesis/ of the source tree when run from elsewhere.
set_source_files_properties(afm/reproduce_cmd.cpp PROPERTIES
  COMPILE_DEFINITIONS "AFM_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/data\"")
# afm plot hamaker / afm report --thesis find it the same way (cli_common.cpp).
set_source_files_properties(afm/cli_common.cpp PROPERTIES
  COMPILE_DEFINITIONS "AFM_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/data\"")
