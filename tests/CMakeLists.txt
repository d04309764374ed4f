find_package(Catch2 CONFIG REQUIRED)
include(Catch)

add_library(turbojav_catch_main OBJECT support/catch_main.cpp)
target_link_libraries(turbojav_catch_main PUBLIC Catch2::Catch2)
# Catch's own runner is not ours to sanitize, and instrumenting it is the single most expensive
# object of a sanitizer build (95 s at -O1); the test code itself stays instrumented.
if(TURBOJAV_SANITIZERS)
  target_compile_options(turbojav_catch_main PRIVATE -fno-sanitize=all)
endif()

# The programs' and data folder's absolute paths, in one object (support/test_paths.hpp).
add_library(turbojav_test_paths OBJECT support/test_paths.cpp)
target_compile_definitions(turbojav_test_paths PRIVATE
  TURBOJAV_TEST_PATH_DATA="${PROJECT_SOURCE_DIR}/data"
  TURBOJAV_TEST_PATH_JAV_SIM="$<TARGET_FILE:jav_sim>")
if(TARGET jav_track AND TARGET jav_render)
  target_compile_definitions(turbojav_test_paths PRIVATE
    TURBOJAV_TEST_PATH_JAV_TRACK="$<TARGET_FILE:jav_track>"
    TURBOJAV_TEST_PATH_JAV_RENDER="$<TARGET_FILE:jav_render>")
endif()

# Unit and regression tests of the engine (one executable; each file one header or area).
file(GLOB TURBOJAV_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/regression/*.cpp)
add_executable(turbojav_tests ${TURBOJAV_TEST_SOURCES} $<TARGET_OBJECTS:turbojav_catch_main>
  $<TARGET_OBJECTS:turbojav_test_paths>)
target_include_directories(turbojav_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support
  ${PROJECT_SOURCE_DIR}/apps/common)
target_link_libraries(turbojav_tests PRIVATE turbojav::sim Catch2::Catch2 nlohmann_json::nlohmann_json
  SUNDIALS::nvecserial)
# test_serial_vector_ops.cpp checks a private kernel of src/ against SUNDIALS' own vector.
target_include_directories(turbojav_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
add_dependencies(turbojav_tests jav_sim)
if(TARGET jav_track AND TARGET jav_render)
  target_compile_definitions(turbojav_tests PRIVATE TURBOJAV_HAVE_TRACKER_APPS)
  add_dependencies(turbojav_tests jav_track jav_render)
endif()
catch_discover_tests(turbojav_tests TEST_PREFIX "unit:" PROPERTIES ENVIRONMENT
  "TURBOJAV_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

# Tracker tests (OpenCV) live in their own executable.
if(TURBOJAV_WITH_TRACKER AND TARGET turbojav_track AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tracker/CMakeLists.txt)
  add_subdirectory(tracker)
endif()

# Fuzz targets of every user-file parser (tests/fuzz/CMakeLists.txt; label "fuzz").
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The Python tests (tests/python) are registered in bindings/CMakeLists.txt, with the module.

# The installed C++ package: cmake --install into build/tests/consumer and build + run
# tests/consumer against it (label "consumer"; scripts/test.sh runs it as its own step).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check.sh)
  add_test(NAME consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check.sh
    ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer)
  set_tests_properties(consumer PROPERTIES LABELS consumer)
endif()
