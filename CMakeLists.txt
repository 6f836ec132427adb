cmake_minimum_required(VERSION 3.10)
project(helix_rod)
# Our shared libraries call their own instances of header templates (Eigen's): libompl, loaded by the node, exports
# weak Eigen instances built with other settings, and without this the dynamic linker may bind our calls to them
# (under ASan + UBSan: JacobiSVD and the aligned free of another build's objects).
set(CMAKE_SHARED_LINKER_FLAGS "${CMAKE_SHARED_LINKER_FLAGS} -Wl,-Bsymbolic-functions")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Werror=return-type)

# Debian's nodelet finds pluginlib, whose CMake (ament) runs Python modules installed for /usr/bin/python3: use the
# Python catkin is told to use (-DPYTHON_EXECUTABLE), not one that comes first on PATH (pyenv).
if(PYTHON_EXECUTABLE AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE "${PYTHON_EXECUTABLE}" CACHE FILEPATH "Python 3 for ament's CMake helpers (pluginlib)")
endif()
find_package(catkin REQUIRED COMPONENTS
  roscpp geometry_msgs nav_msgs visualization_msgs diagnostic_msgs std_msgs
  tf2 tf2_ros tf2_geometry_msgs tf2_eigen message_generation dynamic_reconfigure nodelet pluginlib)
find_package(Eigen3 REQUIRED)
find_package(GSL REQUIRED)
find_package(ompl REQUIRED)  # the planning room only (helix_rod_manipulation)

add_message_files(FILES RodParameters.msg RodConfiguration.msg AxialLoad.msg EllipticConstants.msg)
add_service_files(FILES SolveRod.srv PreviewTipPath.srv PlanTipPath.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs)
# Live parameters: helix_rod/HelixRodConfig.h (C++), helix_rod.cfg.HelixRodConfig (Python).
generate_dynamic_reconfigure_options(cfg/HelixRod.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES helix_rod_core helix_rod_manipulation
  CATKIN_DEPENDS message_runtime geometry_msgs nav_msgs visualization_msgs std_msgs dynamic_reconfigure
  DEPENDS EIGEN3 GSL OMPL)

# --- ROS-free core: Eigen + GSL only --------------------------------------------------------------
# helix_rod_core (the product) and helix_rod_reference (the reference solvers that tests, benchmarks and tools
# link), from the one list of the core's sources; nothing there may include a ROS header.
include(cmake/helix_rod_sources.cmake)
helix_rod_core_libraries()
# The planning room (issue 18: preview, planner, gravity): its own library, so that only it links OMPL.
helix_rod_manipulation_library()

# --- ROS node --------------------------------------------------------------------------------------
add_library(helix_rod_ros src/node/rod_node.cpp src/node/parameters.cpp src/node/frame_resolver.cpp
  src/node/tf_output.cpp src/node/display.cpp src/node/markers.cpp src/node/diagnostics.cpp src/node/solve_service.cpp
  src/node/conversions.cpp src/node/grip_follower.cpp src/node/preview_service.cpp
  src/node/plan_service.cpp)
target_include_directories(helix_rod_ros PUBLIC include ${catkin_INCLUDE_DIRS})
# The manipulation room (preview, planner, gravity) serves ~preview_tip_path and ~plan_tip_path.
target_link_libraries(helix_rod_ros helix_rod_manipulation helix_rod_core ${catkin_LIBRARIES})
add_dependencies(helix_rod_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})

# The plain node and the nodelet (nodelet_plugins.xml, exported in package.xml) share RodNode.
add_executable(helix_rod_node src/node/main.cpp)
target_link_libraries(helix_rod_node helix_rod_ros)
# scripts/bench_node.py: a bare roscpp relay, the baseline of the node's cost per wrench.
add_executable(bench_relay src/node/bench_relay.cpp)
target_include_directories(bench_relay PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(bench_relay ${catkin_LIBRARIES})
add_library(helix_rod_nodelet src/node/rod_nodelet.cpp)
target_link_libraries(helix_rod_nodelet helix_rod_ros ${catkin_LIBRARIES})

# docs/paper_table1.md: rosrun helix_rod paper_table1 > docs/paper_table1.md
add_executable(paper_table1 tools/paper_table1.cpp)
target_link_libraries(paper_table1 helix_rod_core)

install(TARGETS helix_rod_core helix_rod_reference helix_rod_manipulation helix_rod_ros helix_rod_node helix_rod_nodelet bench_relay paper_table1
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch rviz config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS scripts/load_sweep.py scripts/static_frames.py scripts/demo_labels.py
  scripts/roslaunch_until.py scripts/tip_path.py scripts/snap_sweep.py scripts/manipulation_demo.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# --- Benchmarks and the error-vs-runtime report (bench/ owns its own CMakeLists) -------------------
# HELIX_ROD_BENCHMARKS=OFF leaves them out (the CI's all-sanitizer job: no test runs them, and the optimised job
# before has built them).
option(HELIX_ROD_BENCHMARKS "build the benchmarks and report generators (bench/)" ON)
if(HELIX_ROD_BENCHMARKS AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# --- Tests -----------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every test/core/*.cpp is a gtest source of the ROS-free core (no master needed).
  file(GLOB HELIX_ROD_CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/*.cpp)
  if(NOT HELIX_ROD_CORE_TESTS)
    message(FATAL_ERROR "no core tests found in test/core")
  endif()
  # HELIX_ROD_CORE_GTEST=OFF leaves test_core out (the CI's all-sanitizer job: its sanitizer job before runs the same
  # core gtests under the same sanitizers, scripts/run_sanitizers.sh).
  option(HELIX_ROD_CORE_GTEST "build and run the core gtests (test_core)" ON)
  if(HELIX_ROD_CORE_GTEST)
    catkin_add_gtest(test_core ${HELIX_ROD_CORE_TESTS})
    target_link_libraries(test_core helix_rod_reference helix_rod_manipulation ${GTEST_MAIN_LIBRARIES})
  endif()
  # The parameter tables against cfg/HelixRod.cfg (no master needed).
  catkin_add_gtest(test_parameters test/node/test_parameters.cpp)
  target_link_libraries(test_parameters helix_rod_ros ${GTEST_MAIN_LIBRARIES})
  add_rostest_gtest(test_node test/node/test_node.test test/node/test_node.cpp)
  target_link_libraries(test_node helix_rod_ros helix_rod_reference ${catkin_LIBRARIES})
  add_dependencies(test_node ${PROJECT_NAME}_generate_messages_cpp)
  add_rostest(test/node/test_fixed_samples.test DEPENDENCIES test_node)
  add_rostest(test/node/test_ramp.test DEPENDENCIES test_node)
  add_rostest(test/node/test_ramp_fold.test DEPENDENCIES test_node)
  add_rostest(test/rviz/test_rviz_tube.test)
  add_rostest(test/demo/test_demo_headless.test)
  # Node load: a 10 kHz wrench flood, 4 parallel service clients.
  add_rostest_gtest(test_flood test/node/test_flood.test test/node/test_flood.cpp)
  target_link_libraries(test_flood ${catkin_LIBRARIES})
  add_dependencies(test_flood ${PROJECT_NAME}_generate_messages_cpp)
  add_rostest_gtest(test_concurrency test/node/test_concurrency.test test/node/test_concurrency.cpp)
  target_link_libraries(test_concurrency ${catkin_LIBRARIES})
  add_dependencies(test_concurrency ${PROJECT_NAME}_generate_messages_cpp)
  # The display cap: Path and markers at most display_rate a second, the last load always shown.
  add_rostest_gtest(test_display test/node/test_display.test test/node/test_display.cpp)
  target_link_libraries(test_display ${catkin_LIBRARIES})
  add_dependencies(test_display ${PROJECT_NAME}_generate_messages_cpp)
  add_rostest(test/node/test_display_every_load.test DEPENDENCIES test_display)
  # Live parameters through the dynamic_reconfigure client.
  add_rostest(test/node/test_reconfigure.test DEPENDENCIES helix_rod_node)
  # The clamped rod (issue 9): the service's modes 3-5, a node with ~boundary clamped, ~tip_pose; the clamped demo.
  add_rostest_gtest(test_clamped test/node/test_clamped.test test/node/test_clamped.cpp)
  target_link_libraries(test_clamped helix_rod_reference ${catkin_LIBRARIES})
  add_dependencies(test_clamped ${PROJECT_NAME}_generate_messages_cpp helix_rod_node)
  add_rostest(test/node/test_clamped_demo.test DEPENDENCIES helix_rod_node)
  add_rostest_gtest(test_snap_sweep test/node/test_snap_sweep.test test/node/test_snap_sweep.cpp)
  target_link_libraries(test_snap_sweep helix_rod_core ${catkin_LIBRARIES})
  add_dependencies(test_snap_sweep ${PROJECT_NAME}_generate_messages_cpp helix_rod_node)
  # Moving the held rod (issue 18): a gripper in tf, the preview and the planner through the node, the demo.
  add_rostest_gtest(test_grip test/node/test_grip.test test/node/test_grip.cpp)
  target_link_libraries(test_grip helix_rod_reference ${catkin_LIBRARIES})
  add_dependencies(test_grip ${PROJECT_NAME}_generate_messages_cpp helix_rod_node)
  add_rostest_gtest(test_preview_tip_path test/node/test_preview_tip_path.test test/node/test_preview_tip_path.cpp)
  target_link_libraries(test_preview_tip_path helix_rod_reference helix_rod_manipulation ${catkin_LIBRARIES})
  add_dependencies(test_preview_tip_path ${PROJECT_NAME}_generate_messages_cpp helix_rod_node)
  add_rostest_gtest(test_plan_tip_path test/node/test_plan_tip_path.test test/node/test_plan_tip_path.cpp)
  target_link_libraries(test_plan_tip_path helix_rod_reference helix_rod_manipulation ${catkin_LIBRARIES})
  add_dependencies(test_plan_tip_path ${PROJECT_NAME}_generate_messages_cpp helix_rod_node)
  add_rostest(test/demo/test_manipulation_demo.test DEPENDENCIES helix_rod_node)
  # Three RodNodelet in one manager (launch/rods.launch).
  add_rostest_gtest(test_nodelet test/node/test_nodelet.test test/node/test_nodelet.cpp)
  target_link_libraries(test_nodelet ${catkin_LIBRARIES})
  add_dependencies(test_nodelet ${PROJECT_NAME}_generate_messages_cpp helix_rod_nodelet)
endif()
