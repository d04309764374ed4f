# A project that uses an installed turbojav (README "Using the C++ library"); scripts/test.sh
# builds it against `cmake --install build --prefix <tmp>` and runs it.
cmake_minimum_required(VERSION 3.18)
project(turbojav_consumer LANGUAGES CXX)
find_package(turbojav 0.1 CONFIG REQUIRED)
add_executable(fig3_throw fig3_throw.cpp)
target_link_libraries(fig3_throw PRIVATE turbojav::sim)
# The installed data folder (turbojavConfig.cmake), handed to turbojav::set_data_dir().
target_compile_definitions(fig3_throw PRIVATE CONSUMER_DATA_DIR="${turbojav_DATA_DIR}")
