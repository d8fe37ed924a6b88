# ctest -R test_library_has_no_fork: libafm.so imports no function that forks the host
# process (issue 16: a library call must be safe in a multithreaded program). External
# programs (LAMMPS) are started with posix_spawnp, which glibc implements with clone
# (CLONE_VM | CLONE_VFORK) and no atfork handlers. Run as
#   cmake -DNM=<nm> -DLIB=<libafm.so> -P no_fork.cmake
execute_process(COMMAND ${NM} -D --undefined-only ${LIB} OUTPUT_VARIABLE imports RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} -D --undefined-only ${LIB} failed (${rc})")
endif()
# The listing is real: libafm imports malloc (and so every build lists something).
if(NOT imports MATCHES "U malloc(@|\n)")
  message(FATAL_ERROR "no 'malloc' among the imports of ${LIB}: the listing is not what this test expects:\n${imports}")
endif()
foreach(f fork vfork system popen daemon forkpty)
  if(imports MATCHES "U ${f}(@|\n)")
    message(FATAL_ERROR "${LIB} imports ${f}()")
  endif()
endforeach()
message(STATUS "${LIB}: no fork, vfork, system, popen, daemon or forkpty")
