# Error-vs-runtime report (issue 4) and micro-benchmarks of the ROS-free core.
#
# Included by the package's root CMakeLists.txt (catkin), where the targets helix_rod_core and helix_rod_reference
# already exist; the executables then land in devel/lib/helix_rod (rosrun helix_rod error_vs_runtime) and are installed to
# ${CATKIN_PACKAGE_BIN_DESTINATION}.
#
# Also works on its own, building the core from the list in ../cmake/helix_rod_sources.cmake (development, no ROS):
#   cmake -S bench -B /tmp/build_bench && cmake --build /tmp/build_bench -j2
#   /tmp/build_bench/error_vs_runtime --quick --out /tmp/perf
cmake_minimum_required(VERSION 3.10)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(helix_rod_bench CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
endif()

if(NOT TARGET helix_rod_core)
  find_package(Eigen3 REQUIRED)
  find_package(GSL REQUIRED)
  include(${CMAKE_CURRENT_SOURCE_DIR}/../cmake/helix_rod_sources.cmake)
  helix_rod_core_libraries(STATIC)
endif()

if(NOT TARGET helix_rod_manipulation)
  find_package(ompl REQUIRED)
  helix_rod_manipulation_library(STATIC)
endif()

if(DEFINED CATKIN_PACKAGE_BIN_DESTINATION)
  set(HELIX_ROD_BENCH_BIN_DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  set(HELIX_ROD_BENCH_BIN_DESTINATION bin)
endif()

# The timings are only meaningful optimised: force -O2 on these targets even in a Debug build tree.
set(HELIX_ROD_BENCH_OPT $<$<OR:$<CONFIG:Debug>,$<CONFIG:>>:-O2>)

# Reports of the other issues (evr_*.cpp: a function each, called from error_vs_runtime's main).
file(GLOB HELIX_ROD_EVR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/evr_*.cpp)
add_executable(error_vs_runtime error_vs_runtime.cpp ${HELIX_ROD_EVR_SOURCES})
target_link_libraries(error_vs_runtime helix_rod_reference)
target_compile_options(error_vs_runtime PRIVATE ${HELIX_ROD_BENCH_OPT})
install(TARGETS error_vs_runtime RUNTIME DESTINATION ${HELIX_ROD_BENCH_BIN_DESTINATION})

# The clamped rod's report alone (issue 9, docs/clamped.md): evr_clamped --out docs
add_executable(evr_clamped evr_clamped.cpp)
target_compile_definitions(evr_clamped PRIVATE HELIX_ROD_EVR_CLAMPED_MAIN)
target_link_libraries(evr_clamped helix_rod_reference)
target_compile_options(evr_clamped PRIVATE ${HELIX_ROD_BENCH_OPT})

# Planning a gripper path that never snaps (issue 18, docs/manipulation.md): bench_manipulation --pairs 10
add_executable(bench_manipulation bench_manipulation.cpp)
target_link_libraries(bench_manipulation helix_rod_manipulation)
target_compile_options(bench_manipulation PRIVATE ${HELIX_ROD_BENCH_OPT})
install(TARGETS bench_manipulation RUNTIME DESTINATION ${HELIX_ROD_BENCH_BIN_DESTINATION})

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_core bench_core.cpp)
  target_link_libraries(bench_core helix_rod_reference benchmark::benchmark)
  target_compile_options(bench_core PRIVATE ${HELIX_ROD_BENCH_OPT})
  install(TARGETS bench_core RUNTIME DESTINATION ${HELIX_ROD_BENCH_BIN_DESTINATION})
else()
  message(STATUS "helix_rod: Google Benchmark (libbenchmark-dev) not found, bench_core is not built")
endif()

# Generator of docs/stability.md (issue: numerical stability): the regimes of test/core/stability_regimes.h.
#   scripts/make_stability_doc.sh   (or: stability_table --fuzz-log /tmp/helix_rod_fuzz/fuzz.log --out docs/stability.md)
add_executable(stability_table stability_table.cpp)
target_include_directories(stability_table PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../test/core)
target_link_libraries(stability_table helix_rod_reference)
target_compile_options(stability_table PRIVATE ${HELIX_ROD_BENCH_OPT})

# Completeness and cost of the search for every equilibrium of a clamped rod (issue 15, docs/clamped.md):
#   search_coverage --out docs/data
#   search_coverage --recall-only --random 1000 [--neighbours 512 --max-starts 640] --out docs/data   (recall/budget)
add_executable(search_coverage search_coverage.cpp)
target_include_directories(search_coverage PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../test/core)
target_link_libraries(search_coverage helix_rod_core helix_rod_reference)
target_compile_options(search_coverage PRIVATE ${HELIX_ROD_BENCH_OPT})
