add_executable(shapestudy shapestudy.cpp)
target_compile_options(shapestudy PRIVATE ${SS_WARNINGS})
target_link_libraries(shapestudy PRIVATE ss_scene CLI11::CLI11)
