# One libFuzzer executable per fuzz/Fuzz*.cpp, named after its file; `vdbpaint_fuzz` builds them
# all. python_free_scripts/fuzz.sh builds and runs them with the seed corpora in corpus/<name>/.

# The targets link a library of the parsers' folders and files only, not the whole of vdbpaint:
# it compiles in a third of the time (docs/performance.md#fuzzing). A parser that comes to depend
# on another file shows here as an undefined reference; add the file.
file(GLOB_RECURSE VDBPAINT_PARSER_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/vdbpaint/core/*.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/io/*.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/scene/*.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/sample/*.cpp)
list(APPEND VDBPAINT_PARSER_SOURCES
  ${PROJECT_SOURCE_DIR}/vdbpaint/label/StrokeFile.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/learn/ForestFile.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/learn/StreamingForest.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/render/DisplayMode.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/session/EventScript.cpp
  ${PROJECT_SOURCE_DIR}/vdbpaint/session/SessionMode.cpp
  ${PROJECT_BINARY_DIR}/vdbpaint/generated/BuiltinRoom.cpp)
add_library(vdbpaint_parsers STATIC ${VDBPAINT_PARSER_SOURCES})
get_target_property(VDBPAINT_LINK_LIBRARIES vdbpaint LINK_LIBRARIES)
target_link_libraries(vdbpaint_parsers PUBLIC ${VDBPAINT_LINK_LIBRARIES})
target_include_directories(vdbpaint_parsers PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vdbpaint_parsers SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

add_custom_target(vdbpaint_fuzz)
file(GLOB VDBPAINT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Fuzz*.cpp)
foreach(source ${VDBPAINT_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE vdbpaint_parsers)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(vdbpaint_fuzz ${name})
endforeach()

# The binary seeds, written by the library's own writers (fuzz.sh runs it).
add_executable(vdbpaint_fuzz_seeds WriteSeeds.cpp)
set_target_properties(vdbpaint_fuzz_seeds PROPERTIES OUTPUT_NAME vdbpaint-fuzz-seeds)
target_link_libraries(vdbpaint_fuzz_seeds PRIVATE vdbpaint_parsers)
add_dependencies(vdbpaint_fuzz vdbpaint_fuzz_seeds)
