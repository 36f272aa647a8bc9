file(GLOB_RECURSE VDBPAINT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vdbpaint STATIC ${VDBPAINT_SOURCES})
target_include_directories(vdbpaint PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdbpaint PUBLIC
  OpenVDB::openvdb Blosc::blosc ZLIB::ZLIB TBB::tbb Eigen3::Eigen ${OpenCV_LIBS}
  OpenEXR::OpenEXR spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(vdbpaint SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

# The built-in room is samples/room.json, embedded as a raw string at configure time; editing
# room.json reconfigures.
set(VDBPAINT_ROOM_FILE ${PROJECT_SOURCE_DIR}/samples/room.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${VDBPAINT_ROOM_FILE})
file(READ ${VDBPAINT_ROOM_FILE} VDBPAINT_ROOM_JSON)
string(FIND "${VDBPAINT_ROOM_JSON}" ")json\"" VDBPAINT_ROOM_DELIMITER_AT)
if(NOT VDBPAINT_ROOM_DELIMITER_AT EQUAL -1)
  message(FATAL_ERROR "${VDBPAINT_ROOM_FILE} contains ')json\"', which would end the raw string embedding it")
endif()
configure_file(sample/BuiltinRoom.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/BuiltinRoom.cpp @ONLY)
target_sources(vdbpaint PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/BuiltinRoom.cpp)
