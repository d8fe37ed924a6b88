# The Python package `afm` (pybind11 module afm._afm plus the pure-Python files), built
# when AFM_PYTHON is on: by default when pybind11, the Python development files and numpy
# are found (Debian: pybind11-dev, python3-dev, python3-numpy). Importable from the build
# tree (build/python) and installed by `cmake --install` into the interpreter's
# site-packages (AFM_PYTHON_INSTALL_DIR).
set(PYBIND11_FINDPYTHON ON)
# Debian's pybind11 and numpy belong to the system interpreter: prefer it over another
# python3 earlier on PATH (pyenv, a virtualenv) unless Python_EXECUTABLE is given.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python package is not built (Debian: pybind11-dev)")
  return()
endif()
execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy" RESULT_VARIABLE afm_numpy_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT afm_numpy_rc EQUAL 0)
  message(STATUS "numpy not found for ${Python_EXECUTABLE}: the Python package is not built (Debian: python3-numpy)")
  return()
endif()

set(AFM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/afm)
# NO_EXTRAS: no link-time optimisation (its serial LTRANS note would be the one line of
# noise in a clean build) and no strip.
pybind11_add_module(afm_python NO_EXTRAS afm_module.cpp)
set_target_properties(afm_python PROPERTIES OUTPUT_NAME _afm LIBRARY_OUTPUT_DIRECTORY ${AFM_PYTHON_DIR}
  INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}" BUILD_RPATH "$<TARGET_FILE_DIR:afm>")
target_link_libraries(afm_python PRIVATE afm_json afm::afm afm_warnings)
foreach(f __init__.py __init__.pyi py.typed)
  configure_file(afm/${f} ${AFM_PYTHON_DIR}/${f} COPYONLY)
endforeach()

if(NOT AFM_PYTHON_INSTALL_DIR)
  # Debian's default scheme (posix_local) puts /usr/local's packages in
  # /usr/local/lib/python3.X/dist-packages, on the system interpreter's path; another
  # prefix gets the plain posix_prefix layout (add it to PYTHONPATH).
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import sysconfig; p = '${CMAKE_INSTALL_PREFIX}'; s = sysconfig.get_default_scheme(); print(sysconfig.get_path('platlib') if s == 'posix_local' and p == '/usr/local' else sysconfig.get_path('platlib', 'posix_prefix' if s == 'posix_local' else s, vars={'platbase': p, 'base': p}))"
    OUTPUT_VARIABLE AFM_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
message(STATUS "Python package afm: ${Python_EXECUTABLE}, installs into ${AFM_PYTHON_INSTALL_DIR}")
install(TARGETS afm_python LIBRARY DESTINATION ${AFM_PYTHON_INSTALL_DIR}/afm)
install(FILES afm/__init__.py afm/__init__.pyi afm/py.typed DESTINATION ${AFM_PYTHON_INSTALL_DIR}/afm)
set(AFM_PYTHON_BUILT ON CACHE INTERNAL "")
set(AFM_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "")
