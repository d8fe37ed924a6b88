# libFuzzer targets, one per binary reader. Configure a separate build with clang:
#   CXX=clang++ cmake -S . -B build-fuzz -DAFM_FUZZ=ON -DAFM_BUILD_TESTS=OFF -DAFM_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz -j2 && build-fuzz/bin/fuzz_<format> -max_total_time=600 <corpus dir> <seeds>
# Each target feeds bytes to one format's reader and reads every curve; any afm::Error is
# fine, a crash, leak, hang or sanitizer report is a bug. Crashing inputs found go to
# tests/fuzz/regressions/<format>/ and are replayed by test_fuzz_regressions.
function(afm_add_fuzzer format)
  set(t fuzz_${format})
  add_executable(${t} ${CMAKE_CURRENT_SOURCE_DIR}/reader_fuzz.cpp)
  target_compile_definitions(${t} PRIVATE AFM_FUZZ_FORMAT="${format}")
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/libafm/src)
  target_link_libraries(${t} PRIVATE afm::afm)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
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
