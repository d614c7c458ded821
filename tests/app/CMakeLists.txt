# The command line as a careless user meets it (cli_flags_test.py, Debian's python3): every
# numeric flag of every command refused at out-of-range values (the list comes from each
# command's --help), `--out ""`, seeds, the planner's safety flags, JSON numbers too large
# for a double, a mesh in the wrong units, the harness scripts' number flags. Runs the built
# `offsite` on the `tiny` scene (FlagWalk: about 3 minutes on 2 cores; the others seconds),
# and `proxy --footprints` on a GeoPackage (ProxyFormats).
foreach(case FlagWalk OutEmpty Seeds SafetyTypos JsonOverflow ImplausibleSize HarnessFlags
         SatelliteWorldFile ProxyFormats)
  add_test(NAME app/cli/${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_flags_test.py CliFlagsTest.test_${case})
  set_tests_properties(app/cli/${case} PROPERTIES
                       ENVIRONMENT "OFFSITE_BIN=$<TARGET_FILE:offsite>;OFFSITE_SOURCE_DIR=${OFFSITE_SOURCE_DIR}"
                       TIMEOUT 900 SKIP_REGULAR_EXPRESSION "skipped '")
endforeach()
