add_executable(jav_render main.cpp)
target_include_directories(jav_render PRIVATE ${PROJECT_SOURCE_DIR}/apps/common ${PROJECT_SOURCE_DIR}/src/tracker)
target_link_libraries(jav_render PRIVATE turbojav_track turbojav::sim)
target_compile_options(jav_render PRIVATE -Wall -Wextra)
