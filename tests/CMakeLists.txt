# One folder per stage; each adds its own tests with offsite_add_tests.
foreach(stage core scenes planner render mvs evaluate flight app e2e)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
