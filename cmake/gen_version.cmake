# Writes the code version (project version + git describe) into OUT, only when it changed, so
# every build records the commit it was built from.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GIT)
  set(GIT "unknown")
endif()
set(TEXT "#include \"core/version.h\"\nnamespace ss {\nconst char* code_version() { return \"shapestudy ${VERSION} (${GIT})\"; }\n}  // namespace ss\n")
if(EXISTS ${OUT})
  file(READ ${OUT} OLD)
endif()
if(NOT "${OLD}" STREQUAL "${TEXT}")
  file(WRITE ${OUT} "${TEXT}")
endif()
