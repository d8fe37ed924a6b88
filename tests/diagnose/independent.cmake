# Independent evaluation (issue 14, point 4): a stdlib-Python generator written from the
# published force laws (no libafm kernel) makes 34 curves; `afm diagnose` must name exactly
# the hidden effects on >= 90 % of them and nothing on the controls. The shared validation
# set is a second report line (asserted by test_diagnose_eval's owner, not here).
# REQUIRES python3: without an interpreter the test is not registered (a STATUS line says so).
# The ASan build (AFM_SANITIZE, ~10x slower) runs 10 curves spread evenly over the catalogue
# only (AFM_INDEPENDENT_SUBSET; the output names the subset) and leaves the shared set's report
# out (--no-shared), to stay inside its 1200 s timeout; its assertion is then on those 10.
# Release: 70-120 s of CPU (generation + 44 diagnoses, two at a time), 40-60 s wall on an
# idle 2-core machine; the 900 s timeout leaves room for a loaded one.
# REGRESSION BASELINE, not the issue's target: the diagnosis gets 24/34 (71 %) right with
# 1/6 controls named (branch diag14, 2026-12-22: the JKR contact law in the simulator and as
# the contact_compliance form 'jkr' where the Tabor parameter leaves DMT (the two soft JKR
# curves and i_pair_dl_drag now right), on top of the
# linear-superposition double layer, the ripple, the exponential drift settling, the
# probe's own drag, the trials without the Nelder-Mead restart and no effect named that
# grows the whole gap; before: 21/34), so the test asserts >= 64 % (22/34, two curves of
# margin below what was measured; >= 40 % on the 10-curve ASan subset, not re-measured)
# and at most 1 control; the script prints that this is below issue 14's >= 90 % and 0
# controls.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(independent_args --assert --min-rate 0.64 --max-control-fp 1 --work-dir ${CMAKE_CURRENT_BINARY_DIR}/diagnose_independent
      --shared ${AFM_SHARED_DIR}/data/validation/diagnose --jobs 2)
  set(independent_env "AFM_BIN=${PROJECT_BINARY_DIR}/bin/afm")
  set(independent_timeout 900)
  if(AFM_SANITIZE)
    list(APPEND independent_env "AFM_INDEPENDENT_SUBSET=10")
    list(APPEND independent_args --no-shared --min-rate 0.40)
    set(independent_timeout 1200)
  endif()
  add_test(NAME test_diagnose_independent
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/independent_eval.py ${independent_args})
  set_tests_properties(test_diagnose_independent PROPERTIES TIMEOUT ${independent_timeout}
    ENVIRONMENT "${independent_env}" PROCESSORS 2)
else()
  message(STATUS "python3 not found: test_diagnose_independent (independent diagnosis evaluation) not registered")
endif()
