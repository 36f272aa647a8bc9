file(GLOB VDBPAINT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vdbpaint_bench ${VDBPAINT_BENCH_SOURCES})
target_link_libraries(vdbpaint_bench PRIVATE vdbpaint benchmark::benchmark)
target_compile_definitions(vdbpaint_bench PRIVATE VDBPAINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Each benchmark file keeps its own scene constants and fixtures in an anonymous namespace, so
# they compile one by one (a unity batch would redefine them).
set_target_properties(vdbpaint_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin UNITY_BUILD OFF)
