include(GoogleTest)
file(GLOB_RECURSE VDBPAINT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vdbpaint_tests ${VDBPAINT_TEST_SOURCES})
target_link_libraries(vdbpaint_tests PRIVATE vdbpaint GTest::gtest GTest::gtest_main)
target_compile_definitions(vdbpaint_tests PRIVATE
  VDBPAINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  VDBPAINT_CLI="$<TARGET_FILE:vdbpaint_cli>")
add_dependencies(vdbpaint_tests vdbpaint_cli)
if(VDBPAINT_BUILD_VIEWER)
  target_compile_definitions(vdbpaint_tests PRIVATE VDBPAINT_VIEWER="$<TARGET_FILE:vdbpaint_viewer>")
  add_dependencies(vdbpaint_tests vdbpaint_viewer)
endif()
set(VDBPAINT_TEST_ENV "")
if(VDBPAINT_SANITIZE)
  set(VDBPAINT_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()
gtest_discover_tests(vdbpaint_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT "${VDBPAINT_TEST_ENV}")

# Layering: the library's folders include only lower layers (the table is in the script).
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckLayering.cmake)
