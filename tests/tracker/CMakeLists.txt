# Tracker tests (OpenCV): rendered footage of several looks, the bundled sample footage, bad input.
add_executable(turbojav_tracker_tests test_tracker.cpp test_linking.cpp test_orientation.cpp test_sigmas.cpp $<TARGET_OBJECTS:turbojav_catch_main>
  $<TARGET_OBJECTS:turbojav_test_paths>)
target_include_directories(turbojav_tracker_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support
  ${PROJECT_SOURCE_DIR}/src/tracker)
# track_passes.hpp (the unit cases of the passes) uses OpenCV types.
find_package(OpenCV REQUIRED COMPONENTS core)
target_include_directories(turbojav_tracker_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(turbojav_tracker_tests PRIVATE turbojav_track turbojav::sim Catch2::Catch2
  ${OpenCV_LIBS})
target_compile_definitions(turbojav_tracker_tests PRIVATE TURBOJAV_HAVE_TRACKER_APPS)
add_dependencies(turbojav_tracker_tests jav_track jav_sim)
catch_discover_tests(turbojav_tracker_tests TEST_PREFIX "tracker:" PROPERTIES ENVIRONMENT
  "TURBOJAV_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
