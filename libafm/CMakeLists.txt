# libafm. Each area lists its own sources in src/<area>/sources.cmake (no globbing), so
# that work on one area does not touch the lists of another.
set(AFM_SOURCES "")
set(AFM_AREAS core io contact adhesion friction dem diagnose plot fit)
foreach(area IN LISTS AFM_AREAS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/sources.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/sources.cmake)
  endif()
endforeach()

# A shared library: its Ceres, GSL, zip and HDF5 dependencies stay private, so a consumer
# of find_package(afm) needs none of them.
add_library(afm SHARED ${AFM_SOURCES})
add_library(afm::afm ALIAS afm)
set_target_properties(afm PROPERTIES OUTPUT_NAME afm VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(afm
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${FAST_FLOAT_INCLUDE_DIR})
target_compile_features(afm PUBLIC cxx_std_20)
target_link_libraries(afm
  PRIVATE afm_warnings Eigen3::Eigen Ceres::ceres GSL::gsl fmt::fmt nlohmann_json::nlohmann_json
          tomlplusplus::tomlplusplus PkgConfig::LIBZIP PkgConfig::LIBDEFLATE ZLIB::ZLIB PkgConfig::HDF5
          PkgConfig::CRYPTO)
target_compile_definitions(afm PRIVATE AFM_VERSION="${PROJECT_VERSION}")
# The library's exported functions are not interposed by other objects, so the compiler
# may inline calls between them (by default GCC must not inline a function with default
# visibility into its callers in a shared library). Part of the DEM step speed-up of
# docs/dem.md "Bench", together with the hidden System::Impl.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(afm PRIVATE -fno-semantic-interposition)
endif()

install(TARGETS afm EXPORT afmTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/afm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
