# Installs the built project into a temporary prefix, configures and builds the consumer
# project against it with find_package(afm), runs it on a hand-made curve and checks the
# number it prints (k = 0.5 N/m times -4 nm = -2 nN).
set(prefix ${WORK}/prefix)
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix}
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
set(extra "")
if(SANITIZE)
  # The library was built with ASan+UBSan: the consumer must load the same runtime.
  set(extra -DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined)
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${WORK}/build -DCMAKE_PREFIX_PATH=${prefix}
                        -DCMAKE_BUILD_TYPE=Release ${extra}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer configure failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer build failed:\n${out}\n${err}")
endif()
file(WRITE ${WORK}/c.csv "# afm-curve: 1\n# spring_constant: 0.5 N/m\nsegment,z_nm,deflection_nm\napproach,0,0\napproach,1,1\napproach,2,2\nretract,2,2\nretract,1,0\nretract,0,-4\n")
execute_process(COMMAND ${WORK}/build/consumer ${WORK}/c.csv RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "force_nN=-2.000000")
  message(FATAL_ERROR "consumer run failed (${rc}): ${out} ${err}")
endif()
message(STATUS "consumer ok: ${out}")
file(REMOVE_RECURSE ${WORK})
