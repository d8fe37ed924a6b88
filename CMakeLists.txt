cmake_minimum_required(VERSION 3.25)
project(afm VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "AFM force spectroscopy: adhesion, contact mechanics, friction, DEM")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AFM_BUILD_TESTS "Build the tests" ON)
option(AFM_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(AFM_BUILD_TOOLS "Build the afm command-line tool" ON)
option(AFM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AFM_WERROR "Treat warnings as errors" OFF)
option(AFM_FUZZ "Build the libFuzzer targets (clang only; see tests/fuzz)" OFF)
# The Python package (tools/python): built when pybind11 and numpy are found. Not in a
# sanitizer build: an ASan module needs the interpreter started with libasan preloaded.
option(AFM_PYTHON "Build the Python package afm (when pybind11-dev and python3-numpy are found)" ON)
set(AFM_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with the thesis tables and the real instrument files (tests only)")

include(GNUInstallDirs)
include(cmake/AfmWarnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(Ceres REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's libzip CMake config names tools from other packages (zipcmp); use pkg-config.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# libdeflate inflates whole zip entries (JPK channels) 1.7x faster than zlib (docs/performance.md).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
pkg_check_modules(CRYPTO REQUIRED IMPORTED_TARGET libcrypto)
find_path(FAST_FLOAT_INCLUDE_DIR fast_float/fast_float.h REQUIRED)

add_subdirectory(libafm)
if(AFM_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(AFM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AFM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(AFM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# The thesis tables `afm reproduce thesis` reads (found next to the installed tool).
install(DIRECTORY data/thesis DESTINATION ${CMAKE_INSTALL_DATADIR}/afm)

# Package config: find_package(afm) + afm::afm for consumers.
include(CMakePackageConfigHelpers)
install(EXPORT afmTargets NAMESPACE afm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/afm)
configure_package_config_file(cmake/afmConfig.cmake.in
  ${PROJECT_BINARY_DIR}/afmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/afm)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/afmConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/afmConfig.cmake ${PROJECT_BINARY_DIR}/afmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/afm)
