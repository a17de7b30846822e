# One static library per layer; dependencies point one way:
# core <- shapes <- contact <- solver <- measure/io/scene <- apps.
# Heavy third-party headers (HDF5, CGAL, OpenVDB, FCL) stay PRIVATE inside small libraries so their
# flags (CGAL's -frounding-math) never reach the hot loops.

# --- compiled-in data: data/tc105.toml and the built-in cases ---
set(SS_EMBED_FILES ${CMAKE_SOURCE_DIR}/data/tc105.toml ${CMAKE_SOURCE_DIR}/cases/device1.toml
    ${CMAKE_SOURCE_DIR}/cases/device2.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SS_EMBED_FILES})
file(READ ${CMAKE_SOURCE_DIR}/data/tc105.toml SS_TC105_TEXT)
file(READ ${CMAKE_SOURCE_DIR}/cases/device1.toml SS_CASE_DEVICE1)
file(READ ${CMAKE_SOURCE_DIR}/cases/device2.toml SS_CASE_DEVICE2)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/core/embedded_data.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/embedded_data.cpp @ONLY)
# The version is regenerated at every build (git describe), not only at configure time.
add_custom_target(ss_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${CMAKE_SOURCE_DIR}/cmake/gen_version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "code version")

# Each library sees only the source folders of its own layer and those below it: its include
# directory is a folder of links to them (build/layers/<library>/), so an include that points up
# the stack ("solver/world.h" from src/contact) does not build. Libraries above get the union
# through their own view (which holds the lower folders too).
function(ss_library name)
  cmake_parse_arguments(A "" "" "SOURCES;PUBLIC;PRIVATE;LAYERS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  set(view ${CMAKE_BINARY_DIR}/layers/${name})
  file(MAKE_DIRECTORY ${view})
  foreach(l ${A_LAYERS})
    if(NOT EXISTS ${view}/${l})
      file(CREATE_LINK ${CMAKE_SOURCE_DIR}/src/${l} ${view}/${l} SYMBOLIC)
    endif()
  endforeach()
  target_include_directories(${name} PUBLIC ${view})
  target_compile_options(${name} PRIVATE ${SS_WARNINGS})
  target_link_libraries(${name} PUBLIC ${A_PUBLIC} PRIVATE ${A_PRIVATE})
endfunction()

file(GLOB SS_CORE_SRC CONFIGURE_DEPENDS core/*.cpp)
ss_library(ss_core SOURCES ${SS_CORE_SRC} ${CMAKE_CURRENT_BINARY_DIR}/embedded_data.cpp
           ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
           PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE tomlplusplus::tomlplusplus LAYERS core)
add_dependencies(ss_core ss_version)

file(GLOB_RECURSE SS_SHAPES_SRC CONFIGURE_DEPENDS shapes/*.cpp)
list(FILTER SS_SHAPES_SRC EXCLUDE REGEX "(cgal_hull|levelset_vdb)\\.cpp$")
# CGAL's convex hull (potential particles) in its own small library: -frounding-math stays there.
ss_library(ss_cgal_hull SOURCES shapes/potential/cgal_hull.cpp PUBLIC ss_core PRIVATE CGAL::CGAL
           LAYERS core shapes)
# OpenVDB (level-set grids) likewise in its own library; the kernels sample a dense copy.
ss_library(ss_levelset_vdb SOURCES shapes/levelset/levelset_vdb.cpp PUBLIC ss_core
           PRIVATE OpenVDB::openvdb LAYERS core shapes)
ss_library(ss_shapes SOURCES ${SS_SHAPES_SRC} PUBLIC ss_core PRIVATE ss_cgal_hull ss_levelset_vdb
           LAYERS core shapes)

file(GLOB_RECURSE SS_CONTACT_SRC CONFIGURE_DEPENDS contact/*.cpp)
ss_library(ss_contact SOURCES ${SS_CONTACT_SRC} PUBLIC ss_shapes PRIVATE ccd fcl
           LAYERS core shapes contact)
if(NOT SS_ROLLING)
  target_compile_definitions(ss_contact PRIVATE SS_NO_ROLLING)
endif()

file(GLOB SS_SOLVER_SRC CONFIGURE_DEPENDS solver/*.cpp)
ss_library(ss_solver SOURCES ${SS_SOLVER_SRC} PUBLIC ss_contact LAYERS core shapes contact solver)

file(GLOB SS_MEASURE_SRC CONFIGURE_DEPENDS measure/*.cpp)
ss_library(ss_measure SOURCES ${SS_MEASURE_SRC} PUBLIC ss_core LAYERS core measure)

# HDF5 only inside io/h5file.cpp.
ss_library(ss_h5 SOURCES io/h5file.cpp PUBLIC ss_core PRIVATE hdf5::hdf5 LAYERS core io)
# Versions of the geometry libraries wired for the later representations (recorded in outputs).
ss_library(ss_libversions SOURCES io/libversions.cpp PUBLIC ss_core
           PRIVATE CGAL::CGAL ccd fcl OpenVDB::openvdb LAYERS core io)

file(GLOB SS_IO_SRC CONFIGURE_DEPENDS io/*.cpp)
list(REMOVE_ITEM SS_IO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/io/h5file.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/libversions.cpp)
ss_library(ss_io SOURCES ${SS_IO_SRC} PUBLIC ss_solver ss_measure ss_h5 ss_libversions
           LAYERS core shapes contact solver measure io)

file(GLOB SS_SCENE_SRC CONFIGURE_DEPENDS scene/*.cpp)
ss_library(ss_scene SOURCES ${SS_SCENE_SRC} PUBLIC ss_solver ss_measure ss_io
           LAYERS core shapes contact solver measure io scene)
