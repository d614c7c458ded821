# One folder per stage; each adds its own tests with offsite_add_tests.
foreach(stage ${OFFSITE_STAGES} app fuzz e2e docs bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
