# Writes OUT, a header defining OFFSITE_GIT_REVISION (the checkout's HEAD, 12 hex digits,
# or "unknown" outside a checkout), only when its content changes: run at every build so
# that outputs name the revision the binaries were built from, not the one configured.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT rev)
  set(rev "unknown")
endif()
set(content "#define OFFSITE_GIT_REVISION \"${rev}\"\n")
set(old "")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT old STREQUAL content)
  file(WRITE ${OUT} "${content}")
endif()
