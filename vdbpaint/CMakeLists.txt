file(GLOB_RECURSE VDBPAINT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vdbpaint STATIC ${VDBPAINT_SOURCES})
target_include_directories(vdbpaint PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vdbpaint PUBLIC
  OpenVDB::openvdb TBB::tbb Eigen3::Eigen ${OpenCV_LIBS}
  OpenEXR::OpenEXR spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(vdbpaint SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
