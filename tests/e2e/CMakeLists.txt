# End-to-end tests of the harness scripts (Debian's python3: it has numpy and matplotlib).
set(e2e_env "OFFSITE_BUILD_DIR=${CMAKE_BINARY_DIR};OFFSITE_SOURCE_DIR=${OFFSITE_SOURCE_DIR}")
foreach(case RunBenchmarkQuick Resume NightlyRegression BadInput)
  add_test(NAME e2e/${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/harness_test.py HarnessTest.test_${case})
  set_tests_properties(e2e/${case} PROPERTIES ENVIRONMENT "${e2e_env}" TIMEOUT 1500)
endforeach()
# The quick benchmark and the resume test share nothing but the binary; run them one at a
# time so they do not fight over the two cores.
set_tests_properties(e2e/RunBenchmarkQuick e2e/Resume PROPERTIES RUN_SERIAL TRUE)
