add_executable(jav_track main.cpp)
target_include_directories(jav_track PRIVATE ${PROJECT_SOURCE_DIR}/apps/common)
target_link_libraries(jav_track PRIVATE turbojav_track turbojav::sim nlohmann_json::nlohmann_json)
target_compile_options(jav_track PRIVATE -Wall -Wextra)
