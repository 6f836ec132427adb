# The core's sources: one list for the three builds of the core, the package (CMakeLists.txt), the standalone
# core tests (test/core/standalone/CMakeLists.txt) and the benchmarks (bench/CMakeLists.txt). A new core source
# file is added here. Nothing listed may include a ROS header.
#
#   include(<package root>/cmake/helix_rod_sources.cmake)
#   helix_rod_core_libraries()          # or helix_rod_core_libraries(STATIC)
get_filename_component(HELIX_ROD_ROOT ${CMAKE_CURRENT_LIST_DIR}/.. ABSOLUTE)

# The product library helix_rod_core (Eigen + GSL): what the node links.
set(HELIX_ROD_CORE_SOURCES
  src/core/material.cpp
  src/core/util.cpp
  src/core/equilibria/clamped_chart.cpp
  src/core/equilibria/clamped_jacobian.cpp
  src/core/equilibria/clamped_search.cpp
  src/core/equilibria/clamped_solve.cpp
  src/core/equilibria/segmented_pose.cpp
  src/core/equilibria/clamped_summary.cpp
  src/core/equilibria/continuation.cpp
  src/core/equilibria/elliptic.cpp
  src/core/equilibria/general.cpp
  src/core/equilibria/helix.cpp
  src/core/equilibria/steepest_descent.cpp
  src/core/geometry/centerline.cpp
  src/core/geometry/drawable.cpp
  src/core/geometry/frames.cpp
  src/core/geometry/scene.cpp
  src/core/geometry/shape_change.cpp
  src/core/stability/clamped_stability.cpp
  src/core/stability/constant_coefficient.cpp
  src/core/stability/elliptic_stability.cpp
  src/core/stability/integrated.cpp
  src/core/stability/jacobi.cpp
  src/core/stability/chart_scan.cpp
  src/core/stability/stability.cpp
  src/core/follow/answers.cpp
  src/core/follow/report.cpp
  src/core/follow/rod_follower.cpp
  src/core/params/node_parameters.cpp)

# The independent references (Cosserat integrator, discrete rod, shooting): the library helix_rod_reference, which
# tests, benchmarks and tools link; the product does not.
set(HELIX_ROD_REFERENCE_SOURCES
  src/core/reference/cosserat.cpp
  src/core/reference/discrete_rod.cpp
  src/core/reference/multistart.cpp
  src/core/reference/shooting.cpp)

# The planning room (issue 18: preview, planner, gravity): the library helix_rod_manipulation, the only one that
# links OMPL.
set(HELIX_ROD_MANIPULATION_SOURCES
  src/core/manipulation/chart_validity.cpp
  src/core/manipulation/goal_set.cpp
  src/core/manipulation/gravity.cpp
  src/core/manipulation/planner.cpp
  src/core/manipulation/tip_path.cpp)

foreach(_list HELIX_ROD_CORE_SOURCES HELIX_ROD_REFERENCE_SOURCES HELIX_ROD_MANIPULATION_SOURCES)
  set(_absolute)
  foreach(_file ${${_list}})
    list(APPEND _absolute ${HELIX_ROD_ROOT}/${_file})
  endforeach()
  set(${_list} ${_absolute})
endforeach()

# helix_rod_core_libraries([STATIC|SHARED]): the targets helix_rod_core and helix_rod_reference. Needs Eigen3 and
# GSL found by the caller.
function(helix_rod_core_libraries)
  add_library(helix_rod_core ${ARGN} ${HELIX_ROD_CORE_SOURCES})
  target_include_directories(helix_rod_core PUBLIC ${HELIX_ROD_ROOT}/include)
  target_include_directories(helix_rod_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR})
  # Eigen's heap blocks from plain malloc/free, as in Debian's libompl: a process that loads libompl (the node, the
  # planner's tests) shares Eigen's inline functions with it, so both must allocate and free alike. Eigen would switch to
  # its hand-aligned allocator under AddressSanitizer (__SANITIZE_ADDRESS__), and ASan then saw libompl's std::malloc'd
  # blocks freed the hand-aligned way. glibc's malloc is 16-byte aligned on x86-64, all Eigen needs without AVX.
  target_compile_definitions(helix_rod_core PUBLIC EIGEN_MALLOC_ALREADY_ALIGNED=1)
  target_link_libraries(helix_rod_core GSL::gsl GSL::gslcblas)
  add_library(helix_rod_reference ${ARGN} ${HELIX_ROD_REFERENCE_SOURCES})
  target_link_libraries(helix_rod_reference helix_rod_core)
endfunction()

# helix_rod_manipulation_library([STATIC|SHARED]): the target helix_rod_manipulation (after
# helix_rod_core_libraries). Needs OMPL found by the caller (find_package(ompl)).
function(helix_rod_manipulation_library)
  add_library(helix_rod_manipulation ${ARGN} ${HELIX_ROD_MANIPULATION_SOURCES})
  target_include_directories(helix_rod_manipulation SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(helix_rod_manipulation helix_rod_core ${OMPL_LIBRARIES})
endfunction()
