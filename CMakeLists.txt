cmake_minimum_required(VERSION 3.20)
# Language C is needed by find_package(MPI COMPONENTS C), which VTK pulls in.
project(vdbpaint VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VDBPAINT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VDBPAINT_TSAN "Build with ThreadSanitizer" OFF)
option(VDBPAINT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VDBPAINT_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(VDBPAINT_FUZZ "Build the libFuzzer targets in fuzz/ (clang; ASan + UBSan)" OFF)

# Rebuilds (another build folder, another checkout) reuse objects through ccache when it is installed.
find_program(VDBPAINT_CCACHE ccache)
if(VDBPAINT_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${VDBPAINT_CCACHE})
endif()

# Sources compile in batches of 8 (one translation unit each): a fresh build takes about half the
# CPU time, since each batch parses and instantiates the OpenVDB, TBB and OpenCV headers once
# (docs/performance.md#build-time). OFF rebuilds only the edited file, for quick edit-compile cycles.
option(VDBPAINT_UNITY_BUILD "Compile the sources in batches (CMake's unity build)" ON)
set(CMAKE_UNITY_BUILD ${VDBPAINT_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)

add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)
if(VDBPAINT_SANITIZE)
  # -O1 with line tables, as for TSan: reports keep file and line, and each file compiles in less
  # time and memory than at RelWithDebInfo's -O2 -g (docs/performance.md#sanitizers).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
# TSan cannot run together with ASan: one of the two per build folder.
if(VDBPAINT_TSAN AND VDBPAINT_SANITIZE)
  message(FATAL_ERROR "VDBPAINT_TSAN and VDBPAINT_SANITIZE are mutually exclusive")
endif()
if(VDBPAINT_TSAN)
  # -O1 as TSan advises: reports keep their frames, and it compiles faster.
  add_compile_options(-fsanitize=thread -O1 -g1)
  add_link_options(-fsanitize=thread)
endif()
# Fuzzing: the library with coverage instrumentation and ASan + UBSan; the targets add libFuzzer.
if(VDBPAINT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VDBPAINT_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  # Invalid bool and enum loads stay recoverable: OpenVDB's headers read them straight from the
  # file, and fuzz/ubsan.supp suppresses those (fuzz.sh halts on every other report).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -fsanitize-recover=bool,enum)
  add_link_options(-fsanitize=address,undefined)
endif()

# Order matters on Debian: TBB (config mode) first, then VTK (if any), and only then the OpenVDB
# module path, or VTK's and OpenVDB's FindTBB collide.
find_package(TBB CONFIG REQUIRED)
option(VDBPAINT_BUILD_VIEWER "Build vdbpaint-viewer (VTK)" ON)
if(VDBPAINT_BUILD_VIEWER)
  find_package(MPI COMPONENTS C)
  # The optional components are those OpenCV's viz module (under opencv_rgbd, the tracking
  # comparison) names as link dependencies: they must be targets, with theirs (JsonCpp) found.
  find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel RenderingCore RenderingOpenGL2 RenderingFreeType
               RenderingUI InteractionStyle IOImage
               OPTIONAL_COMPONENTS FiltersExtraction FiltersSources FiltersTexture IOExport IOGeometry IOPLY RenderingLOD)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs ml rgbd)
find_package(OpenEXR CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
# Linked directly: vdbpaint replaces OpenVDB 10's Blosc and zip chunk readers (scene/internal/VdbLayout.h).
find_package(Blosc REQUIRED)
find_package(ZLIB REQUIRED)

add_subdirectory(vdbpaint)
add_subdirectory(apps)
if(VDBPAINT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(VDBPAINT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(VDBPAINT_FUZZ)
  add_subdirectory(fuzz)
endif()
