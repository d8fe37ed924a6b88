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
# REGRESSION BASELINE, not the issue's target: the diagnosis gets 26/34 (76 %) right with
# 0/6 controls named (branch diag14c, 2026-12-22: acceptance by a likelihood-ratio test at
# a stated false-alarm rate of 0.01 per step on the effective sample count, samples beside
# a model jump left out, far-field noise from the quieter far field; 27/34 on an
# intermediate commit, 24/34 before the branch). The rate moved by one or two curves
# between runs of the changes (pairs near the noise), so the test asserts >= 70 % (24/34,
# two curves below what was measured) and no control with a named effect (measured 0/6,
# and 2 of 60 controls of seeds 15-24 with bench/diagnose_false_alarm.py: a false alarm on
# this seed's 6 would be a change, not chance, as the set is deterministic); >= 40 % on
# the 10-curve ASan subset (not re-measured). The script prints that this is below issue
# 14's >= 90 %.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(independent_args --assert --min-rate 0.70 --max-control-fp 0 --work-dir ${CMAKE_CURRENT_BINARY_DIR}/diagnose_independent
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
