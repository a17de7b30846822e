find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# One test binary per layer keeps rebuilds small; every file is *_test.cpp.
file(GLOB_RECURSE SS_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(ss_tests ${SS_TEST_SRC} support/test_util.cpp)
target_include_directories(ss_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(ss_tests PRIVATE ${SS_WARNINGS})
target_link_libraries(ss_tests PRIVATE ss_scene GTest::gtest GTest::gtest_main)
target_compile_definitions(ss_tests PRIVATE
  SS_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SS_APP="$<TARGET_FILE:shapestudy>")
add_dependencies(ss_tests shapestudy)
# ctest runs two tests at a time on two cores: each test one OpenMP thread (tests that need more
# threads, e.g. the determinism test, ask for them explicitly).
gtest_discover_tests(ss_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)

add_test(NAME scripts_compare
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_compare.py)
add_test(NAME scripts_outputs
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_outputs.py
                 $<TARGET_FILE:shapestudy> ${CMAKE_SOURCE_DIR})
set_tests_properties(scripts_outputs PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 TIMEOUT 900)

add_test(NAME scripts_device_meshes
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_device_meshes.py
                 $<TARGET_FILE:shapestudy>)
set_tests_properties(scripts_device_meshes PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 TIMEOUT 600)

add_test(NAME scripts_rest_fraction
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_rest_fraction.py)

find_program(SS_MPIRUN mpirun)
add_test(NAME scripts_accuracy_front
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_accuracy_front.py
                 $<TARGET_FILE:shapestudy>)
add_test(NAME scripts_sweep
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_sweep.py
                 $<TARGET_FILE:shapestudy> ${SS_MPIRUN})
set_tests_properties(scripts_sweep PROPERTIES TIMEOUT 900)
if(MPI_CXX_FOUND AND SS_MPIRUN)
  add_test(NAME mpi_trials
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/scripts/test_mpi_trials.py
                   $<TARGET_FILE:shapestudy> ${SS_MPIRUN})
endif()

# The layers: an include that points up does not build (tests/layering/check_layers.cmake).
add_test(NAME layering
         COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DLAYERS=${CMAKE_BINARY_DIR}/layers
                 -P ${CMAKE_SOURCE_DIR}/tests/layering/check_layers.cmake
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
