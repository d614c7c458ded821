# Analytic and real-data tests (gtest); offsite_scenes loads the DenHaag scene / mesh.
offsite_add_tests(evaluate LIBS offsite_evaluate offsite_scenes TIMEOUT 300)

# Independent cross-check against Open3D, through the `offsite evaluate` command. It needs
# a python3 that imports open3d (Debian's python3-open3d lives in /usr/bin/python3, which
# a pyenv or venv python3 on PATH may hide); without one the test skips (exit code 77).
find_program(OFFSITE_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(OFFSITE_PATH_PYTHON3 NAMES python3)
set(offsite_open3d_python "")
foreach(candidate ${OFFSITE_SYSTEM_PYTHON3} ${OFFSITE_PATH_PYTHON3})
  if(NOT offsite_open3d_python AND candidate)
    execute_process(COMMAND ${candidate} -c "import open3d"
      RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET TIMEOUT 60)
    if(rc EQUAL 0)
      set(offsite_open3d_python ${candidate})
    endif()
  endif()
endforeach()
if(NOT offsite_open3d_python)
  message(STATUS "evaluate: no python3 imports open3d; evaluate/open3d_crosscheck will skip")
  set(offsite_open3d_python ${OFFSITE_PATH_PYTHON3})
endif()
if(offsite_open3d_python)
  add_test(NAME evaluate/open3d_crosscheck
    COMMAND ${offsite_open3d_python} ${CMAKE_CURRENT_SOURCE_DIR}/open3d_crosscheck.py
      --offsite $<TARGET_FILE:offsite> --work ${CMAKE_CURRENT_BINARY_DIR}/open3d_crosscheck)
  set_tests_properties(evaluate/open3d_crosscheck PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
