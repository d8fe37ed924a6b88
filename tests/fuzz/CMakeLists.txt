# libFuzzer targets. Configure a separate build with clang:
#   CXX=clang++ cmake -S . -B build-fuzz -DAFM_FUZZ=ON -DAFM_BUILD_TESTS=OFF -DAFM_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz -j2 --target afm_fuzzers
#   tests/fuzz/run.sh [SECONDS] [TARGET...]      (seeds each corpus, then runs each target)
# fuzz_<format>: bytes go to one format's reader (reader_fuzz.cpp), which reads every curve.
# fuzz_text_<format>: the same reader with a structure-aware mutator (text_mutator.cpp)
# that edits lines, cells, numbers, separators, header keys, encodings and JSON nesting.
# Any afm::Error is fine; a crash, leak, hang, out-of-memory or sanitizer report is a bug.
# Crashing inputs found go to tests/fuzz/regressions/<format>/ and are replayed by
# test_fuzz_regressions.
#
# The readers (core + io) are compiled once into a static library of their own, so a fuzz
# build does not compile the analyses (Ceres, Eigen) with sanitizers.
set(AFM_SOURCES "")
foreach(area core io)
  include(${PROJECT_SOURCE_DIR}/libafm/src/${area}/sources.cmake)
endforeach()
list(TRANSFORM AFM_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/libafm/)
add_library(afm_fuzz_io STATIC ${AFM_SOURCES})
target_include_directories(afm_fuzz_io
  PUBLIC ${PROJECT_SOURCE_DIR}/libafm/include ${PROJECT_SOURCE_DIR}/libafm/src
  PRIVATE ${FAST_FLOAT_INCLUDE_DIR})
target_compile_definitions(afm_fuzz_io PRIVATE AFM_VERSION="${PROJECT_VERSION}")
target_link_libraries(afm_fuzz_io
  PUBLIC fmt::fmt nlohmann_json::nlohmann_json PkgConfig::LIBZIP PkgConfig::LIBDEFLATE ZLIB::ZLIB PkgConfig::HDF5
         PkgConfig::CRYPTO)

add_custom_target(afm_fuzzers)
function(afm_add_fuzzer format)
  set(t fuzz_${format})
  add_executable(${t} ${CMAKE_CURRENT_SOURCE_DIR}/reader_fuzz.cpp)
  target_compile_definitions(${t} PRIVATE AFM_FUZZ_FORMAT="${format}")
  target_link_libraries(${t} PRIVATE afm_fuzz_io)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  add_dependencies(afm_fuzzers ${t})
endfunction()
function(afm_add_text_fuzzer format)
  set(t fuzz_text_${format})
  add_executable(${t} ${CMAKE_CURRENT_SOURCE_DIR}/reader_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/text_mutator.cpp)
  target_compile_definitions(${t} PRIVATE AFM_FUZZ_FORMAT="${format}" AFM_FUZZ_TEXT=1)
  target_link_libraries(${t} PRIVATE afm_fuzz_io)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  add_dependencies(afm_fuzzers ${t})
endfunction()

# One line per binary format (added with each reader).
afm_add_fuzzer(native)
afm_add_fuzzer(ibw)
afm_add_fuzzer(nanoscope)
afm_add_fuzzer(park-tiff)
afm_add_fuzzer(afm-workshop-map)
afm_add_fuzzer(chiaro)
afm_add_fuzzer(afmformats-h5)
afm_add_fuzzer(jpk)
# Structure-aware targets, one per text format.
afm_add_text_fuzzer(native)
afm_add_text_fuzzer(jpk-text)
afm_add_text_fuzzer(delimited)
afm_add_text_fuzzer(nanoscope-text)
afm_add_text_fuzzer(afmformats-tab)
