#include "test_paths.hpp"

#ifndef TURBOJAV_TEST_PATH_DATA
#define TURBOJAV_TEST_PATH_DATA "data"
#endif
#ifndef TURBOJAV_TEST_PATH_JAV_SIM
#define TURBOJAV_TEST_PATH_JAV_SIM "jav_sim"
#endif
#ifndef TURBOJAV_TEST_PATH_JAV_TRACK
#define TURBOJAV_TEST_PATH_JAV_TRACK ""
#endif
#ifndef TURBOJAV_TEST_PATH_JAV_RENDER
#define TURBOJAV_TEST_PATH_JAV_RENDER ""
#endif

namespace turbojav::test {
const char* source_data_dir() { return TURBOJAV_TEST_PATH_DATA; }
const char* jav_sim_path() { return TURBOJAV_TEST_PATH_JAV_SIM; }
const char* jav_track_path() { return TURBOJAV_TEST_PATH_JAV_TRACK; }
const char* jav_render_path() { return TURBOJAV_TEST_PATH_JAV_RENDER; }
}  // namespace turbojav::test
