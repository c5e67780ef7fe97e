cmake_minimum_required(VERSION 3.20)
project(bbn VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(BBN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BBN_BUILD_SLOW_TESTS "Build the slow tests (tests/slow/) with the others" ON)
option(BBN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(BBN_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer (clang++)" OFF)
option(BBN_FUZZ "Build the libFuzzer targets in tests/fuzz/ (clang++; implies BBN_SANITIZE)" OFF)
option(BBN_BUILD_PYTHON "Build the Python module (pybind11) into build/python/bbn" ON)
option(BBN_BUILD_PACKAGE "Build the shared library libbbn.so and the install rules (make install)" ON)

# Sanitizer and fuzzing builds (`make test-sanitize`, `make fuzz`): every target, the library
# included, is compiled with ASan + UBSan at -O1 with line tables (the last -O wins over the build
# type's).
# With BBN_FUZZ the code is also instrumented for libFuzzer's coverage (fuzzer-no-link); the
# tests and the CLI still link without libFuzzer (the sanitizer runtime has weak definitions of
# the coverage callbacks), so one build can serve both the sanitized tests and the fuzz targets.
# The huge-page operator new (tools/alloc) is left out: ASan must own the allocator. No benchmarks.
if(BBN_FUZZ)
  set(BBN_SANITIZE ON)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BBN_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
endif()
if(BBN_SANITIZE)
  set(BBN_SANITIZERS address,undefined)
  # Line tables are all a sanitizer report's stack trace needs (file:line of every frame); full
  # debug info would make the objects 3-5x larger and the build ~10 % slower.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(BBN_SANITIZE_DEBUG -gline-tables-only)
  else()
    set(BBN_SANITIZE_DEBUG -g1)
  endif()
  add_compile_options(-fsanitize=${BBN_SANITIZERS} -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -O1 ${BBN_SANITIZE_DEBUG})
  add_link_options(-fsanitize=${BBN_SANITIZERS})
  if(BBN_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
  set(BBN_BUILD_BENCH OFF)
  # A Python extension cannot be loaded under ASan without preloading its runtime into the
  # interpreter, and the package is the same objects as the library: neither is built here.
  set(BBN_BUILD_PYTHON OFF)
  set(BBN_BUILD_PACKAGE OFF)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
# Canny edges and distance transforms for the stippling measures (src/apps/stipple_metrics.cpp),
# video decode / encode (videoio: src/io/video.cpp only) and optical flow (video:
# src/apps/optical_flow.cpp only) and float PFM / TIFF tensor fields (imgcodecs:
# src/io/tensor_field.cpp only). Debian's libopencv-{core,imgproc,imgcodecs,videoio,video}-dev ship
# no OpenCVConfig.cmake (only the libopencv-dev meta-package does), so fall back to finding the
# libraries directly.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio video)
if(NOT OpenCV_FOUND)
  find_path(OpenCV_INCLUDE_DIRS opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  find_path(OPENCV_VIDEOIO_INCLUDE_DIR opencv2/videoio.hpp PATH_SUFFIXES opencv4 REQUIRED)
  find_path(OPENCV_VIDEO_INCLUDE_DIR opencv2/video.hpp PATH_SUFFIXES opencv4 REQUIRED)
  find_library(OPENCV_CORE_LIB opencv_core REQUIRED)
  find_library(OPENCV_IMGPROC_LIB opencv_imgproc REQUIRED)
  find_library(OPENCV_IMGCODECS_LIB opencv_imgcodecs REQUIRED)
  find_library(OPENCV_VIDEOIO_LIB opencv_videoio REQUIRED)
  find_library(OPENCV_VIDEO_LIB opencv_video REQUIRED)
  set(OpenCV_LIBS ${OPENCV_VIDEO_LIB} ${OPENCV_VIDEOIO_LIB} ${OPENCV_IMGCODECS_LIB}
                  ${OPENCV_IMGPROC_LIB} ${OPENCV_CORE_LIB})
endif()

# Geometry: CGAL (header-only in Debian 12: normal estimation, reconstruction, Hausdorff, AABB
# trees) and Embree (ray casting for renders). Only a few .cpp files of the domain and apps layers
# include them (see docs/ARCHITECTURE.md, "Heavy headers").
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)
find_package(embree 3 REQUIRED)

set(BBN_WARNINGS -Wall -Wextra -Wpedantic)
# The library's objects go into the static libbbn.a (the CLI, tests, benchmarks), the shared
# libbbn.so (the installed package) and the Python extension, so they are position-independent.
# -fno-semantic-interposition lets gcc inline and clone the library's own functions as it does
# without -fPIC (a call inside libbbn.so is never redirected to another library's symbol).
set(BBN_PIC_OPTIONS "")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(BBN_PIC_OPTIONS -fno-semantic-interposition)
endif()

# One library, its sources grouped by layer (see docs/ARCHITECTURE.md).
file(GLOB_RECURSE BBN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER BBN_SOURCES EXCLUDE REGEX "_cgal\\.cpp$")
add_library(bbn STATIC ${BBN_SOURCES})
set_target_properties(bbn PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(bbn PRIVATE ${BBN_PIC_OPTIONS})
target_include_directories(bbn PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_include_directories(bbn SYSTEM PRIVATE ${STB_INCLUDE_DIR})
target_link_libraries(bbn PUBLIC Eigen3::Eigen TBB::tbb fmt::fmt nlohmann_json::nlohmann_json
                              PRIVATE nanoflann::nanoflann PkgConfig::FFTW3)
target_compile_options(bbn PRIVATE ${BBN_WARNINGS})
target_include_directories(bbn SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(bbn PRIVATE ${OpenCV_LIBS} embree)
# The sources that include CGAL are named *_cgal.cpp and compiled apart: CGAL's flags (gcc's
# -frounding-math, which its interval arithmetic needs) stay out of the other sources' hot loops.
file(GLOB_RECURSE BBN_CGAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*_cgal.cpp)
if(BBN_CGAL_SOURCES)
  add_library(bbn_cgal OBJECT ${BBN_CGAL_SOURCES})
  set_target_properties(bbn_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(bbn_cgal PRIVATE ${BBN_PIC_OPTIONS})
  target_include_directories(bbn_cgal PRIVATE ${CMAKE_SOURCE_DIR}/include)
  target_link_libraries(bbn_cgal PRIVATE CGAL::CGAL Eigen3::Eigen TBB::tbb fmt::fmt)
  target_compile_options(bbn_cgal PRIVATE ${BBN_WARNINGS})
  target_sources(bbn PRIVATE $<TARGET_OBJECTS:bbn_cgal>)
  target_link_libraries(bbn PRIVATE gmp mpfr)
endif()

# Large allocations on transparent huge pages: linked into bbn's executables only (see the file);
# not in a sanitizer build, where the sanitizer's allocator must see every allocation.
if(BBN_SANITIZE)
  set(BBN_EXE_ALLOC "")
else()
  add_library(bbn_huge_pages OBJECT ${CMAKE_SOURCE_DIR}/tools/alloc/huge_pages.cpp)
  target_compile_options(bbn_huge_pages PRIVATE ${BBN_WARNINGS})
  set(BBN_EXE_ALLOC bbn_huge_pages)
endif()

# The command line: every tools/bbn source but main.cpp is a library (the bbn executable and the
# CLI fuzz target link it); main.cpp is the executable.
file(GLOB BBN_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/bbn/*.cpp)
list(FILTER BBN_TOOL_SOURCES EXCLUDE REGEX "/tools/bbn/main\\.cpp$")
add_library(bbn_cli_lib STATIC ${BBN_TOOL_SOURCES})
# Position-independent too: the Python module links it (the same domain specs, parsers, messages
# and report keys as the CLI).
set_target_properties(bbn_cli_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(bbn_cli_lib PRIVATE ${BBN_PIC_OPTIONS})
target_include_directories(bbn_cli_lib PUBLIC ${CMAKE_SOURCE_DIR}/tools/bbn)
target_link_libraries(bbn_cli_lib PUBLIC bbn CLI11::CLI11)
target_compile_options(bbn_cli_lib PRIVATE ${BBN_WARNINGS})

add_executable(bbn_cli ${CMAKE_SOURCE_DIR}/tools/bbn/main.cpp)
set_target_properties(bbn_cli PROPERTIES OUTPUT_NAME bbn RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(bbn_cli PRIVATE bbn_cli_lib ${BBN_EXE_ALLOC})
target_compile_options(bbn_cli PRIVATE ${BBN_WARNINGS})

# The installable package (libbbn.so, headers, CLI, CMake config; cmake/package.cmake) and the
# Python module (cmake/python.cmake).
if(BBN_BUILD_PACKAGE)
  include(cmake/package.cmake)
endif()
if(BBN_BUILD_TESTS)
  enable_testing()
endif()
if(BBN_BUILD_PYTHON)
  include(cmake/python.cmake)
endif()
# make install into a temporary prefix, then examples/cpp built against it and run (and the
# installed Python module imported): tests/package/consume.
if(BBN_BUILD_TESTS AND BBN_BUILD_PACKAGE)
  add_test(NAME Package.InstallBuildAndRunTheConsumer
           COMMAND ${CMAKE_SOURCE_DIR}/tests/package/consume ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                   $<$<BOOL:${BBN_BUILD_PYTHON}>:${Python3_EXECUTABLE}>)
  set_tests_properties(Package.InstallBuildAndRunTheConsumer PROPERTIES LABELS package TIMEOUT 600)
endif()

if(BBN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Fast tests: everything under tests/ except tests/slow/.
  file(GLOB_RECURSE BBN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  list(FILTER BBN_TEST_SOURCES EXCLUDE REGEX "/tests/slow/")
  list(FILTER BBN_TEST_SOURCES EXCLUDE REGEX "/tests/support/")
  list(FILTER BBN_TEST_SOURCES EXCLUDE REGEX "/tests/fuzz/")
  file(GLOB BBN_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/support/*.cpp)
  add_executable(bbn_tests ${BBN_TEST_SOURCES} ${BBN_TEST_SUPPORT})
  target_link_libraries(bbn_tests PRIVATE bbn GTest::gtest_main nanoflann::nanoflann
                                          ${BBN_EXE_ALLOC})
  target_include_directories(bbn_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_options(bbn_tests PRIVATE ${BBN_WARNINGS})
  target_compile_definitions(bbn_tests PRIVATE BBN_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               BBN_CLI="$<TARGET_FILE:bbn_cli>")
  add_dependencies(bbn_tests bbn_cli)
  gtest_discover_tests(bbn_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast TIMEOUT 300)

  # Slow tests (large N, real images): labelled "slow"; `make test` runs them too.
  file(GLOB_RECURSE BBN_SLOW_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/slow/*.cpp)
  if(BBN_SLOW_SOURCES AND BBN_BUILD_SLOW_TESTS)
    add_executable(bbn_slow_tests ${BBN_SLOW_SOURCES} ${BBN_TEST_SUPPORT})
    target_link_libraries(bbn_slow_tests PRIVATE bbn GTest::gtest_main nanoflann::nanoflann
                                                 ${BBN_EXE_ALLOC})
    target_include_directories(bbn_slow_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_options(bbn_slow_tests PRIVATE ${BBN_WARNINGS})
    target_compile_definitions(bbn_slow_tests PRIVATE BBN_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                      BBN_CLI="$<TARGET_FILE:bbn_cli>")
    add_dependencies(bbn_slow_tests bbn_cli)
    gtest_discover_tests(bbn_slow_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 900)
  endif()
endif()

if(BBN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB BBN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${BBN_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE bbn benchmark::benchmark ${BBN_EXE_ALLOC})
    target_compile_options(${name} PRIVATE ${BBN_WARNINGS})
    target_compile_definitions(${name} PRIVATE BBN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  endforeach()
endif()

# libFuzzer targets (tests/fuzz/*.cpp, one program each; `make fuzz`). `cmake --build B --target
# bbn_fuzzers` builds only them.
if(BBN_FUZZ)
  file(GLOB BBN_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/*.cpp)
  add_custom_target(bbn_fuzzers)
  foreach(src ${BBN_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${BBN_WARNINGS} -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    if(name STREQUAL "fuzz_cli")
      target_link_libraries(${name} PRIVATE bbn_cli_lib)
    else()
      target_link_libraries(${name} PRIVATE bbn)
    endif()
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(bbn_fuzzers ${name})
  endforeach()
endif()
