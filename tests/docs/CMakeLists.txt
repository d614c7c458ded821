# The documentation: every relative link of README.md and docs/*.md resolves, and every
# command README.md lists answers --help (scripts/check-docs; python3 standard library only).
add_test(NAME docs/check
         COMMAND /usr/bin/python3 ${OFFSITE_SOURCE_DIR}/scripts/check-docs --offsite $<TARGET_FILE:offsite>
         WORKING_DIRECTORY ${OFFSITE_SOURCE_DIR})
