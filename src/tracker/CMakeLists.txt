# turbojav_track: the OpenCV video tracker and the footage renderer used to test it.
# OpenCV stays PRIVATE: the public header tracker.hpp has no OpenCV types.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio photo calib3d)
file(GLOB TURBOJAV_TRACK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(turbojav_track STATIC ${TURBOJAV_TRACK_SOURCES})
add_library(turbojav::track ALIAS turbojav_track)
set_target_properties(turbojav_track PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(turbojav_track PRIVATE ${OpenCV_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(turbojav_track
  PUBLIC turbojav::sim
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_compile_options(turbojav_track PRIVATE -Wall -Wextra)
# An optimisation flag for the tracker alone, after the build's own: the -O0 sanitizer build of
# scripts/test.sh uses -O1 here, where the video fuzz target's pixel loops set the run time.
set(TURBOJAV_TRACKER_OPT "" CACHE STRING "Extra optimisation flag of the tracker library, e.g. -O1")
if(TURBOJAV_TRACKER_OPT)
  target_compile_options(turbojav_track PRIVATE ${TURBOJAV_TRACKER_OPT})
endif()
