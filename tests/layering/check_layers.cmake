# Each layer sees only its own source folders and those below it (src/CMakeLists.txt, ss_library
# LAYERS): an include that points up the stack must not build. For each (layer view, upper header)
# pair this compiles a one-line probe against the view alone and expects "No such file".
#   cmake -DCXX=... -DLAYERS=<build>/layers -P check_layers.cmake
set(cases
  "ss_core|shapes/shape.h"
  "ss_shapes|contact/pair_table.h"
  "ss_contact|solver/world.h"
  "ss_solver|scene/case.h"
  "ss_measure|solver/world.h"
  "ss_io|scene/runner.h")
set(failed 0)
foreach(c ${cases})
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 lib)
  list(GET parts 1 header)
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/probe_${lib}.cpp)
  file(WRITE ${probe} "#include \"${header}\"\n")
  execute_process(COMMAND ${CXX} -std=c++20 -fsyntax-only -I${LAYERS}/${lib} ${probe}
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(rc EQUAL 0 OR NOT err MATCHES "No such file")
    message(SEND_ERROR "${lib} can include ${header}: the layering is not enforced (${err})")
    math(EXPR failed "${failed} + 1")
  else()
    message(STATUS "${lib}: ${header} is out of reach, as it must be")
  endif()
endforeach()
if(failed GREATER 0)
  message(FATAL_ERROR "${failed} layering probes built")
endif()
