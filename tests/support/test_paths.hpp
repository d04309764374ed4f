#pragma once
// Paths of the build's programs and of the source tree's data folder. They are compiled into
// test_paths.cpp alone: a per-file define keeps absolute paths off every other test object's
// command line, so ccache can share those objects between checkouts of the tree.
namespace turbojav::test {
const char* source_data_dir();  ///< the source tree's data/
const char* jav_sim_path();     ///< the jav_sim of this build
const char* jav_track_path();   ///< the jav_track of this build ("" without the tracker)
const char* jav_render_path();  ///< the jav_render of this build ("" without the tracker)
}  // namespace turbojav::test

#define TURBOJAV_TEST_DATA_DIR ::turbojav::test::source_data_dir()
#define TURBOJAV_JAV_SIM ::turbojav::test::jav_sim_path()
#ifdef TURBOJAV_HAVE_TRACKER_APPS
#define TURBOJAV_JAV_TRACK ::turbojav::test::jav_track_path()
#define TURBOJAV_JAV_RENDER ::turbojav::test::jav_render_path()
#endif
