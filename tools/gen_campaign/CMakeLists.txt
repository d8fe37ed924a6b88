# Generator of data/thesis-campaign/ (see data/thesis-campaign.md): synthetic native-format
# curves standing in for the thesis' dry-air pull-off campaign against Si3N4.
add_executable(afm_gen_campaign gen_campaign.cpp)
set_target_properties(afm_gen_campaign PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(afm_gen_campaign PRIVATE afm::afm afm_warnings fmt::fmt ZLIB::ZLIB)
