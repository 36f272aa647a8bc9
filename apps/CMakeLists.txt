file(GLOB VDBPAINT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vdbpaint/*.cpp)
add_executable(vdbpaint_cli ${VDBPAINT_CLI_SOURCES})
set_target_properties(vdbpaint_cli PROPERTIES OUTPUT_NAME vdbpaint RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(vdbpaint_cli PRIVATE vdbpaint CLI11::CLI11)
