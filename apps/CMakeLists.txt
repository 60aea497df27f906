# The icedem command: CLI11 subcommands only, no physics here.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(icedem ${APP_SOURCES})
target_link_libraries(icedem PRIVATE icedem_study icedem_calibrate icedem_parallel icedem_io icedem_datasets icedem_dem CLI11::CLI11)
set_target_properties(icedem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(icedem PRIVATE ${PROJECT_SOURCE_DIR})
