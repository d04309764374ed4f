# Benchmarks (issue 9). `bash benchmarks/run.sh` builds and runs everything and prints the
# README table; speed is measured here, never asserted in tests.
find_package(Catch2 CONFIG REQUIRED)

# Catch2 BENCHMARK cases, tagged [!benchmark] (run: turbojav_bench "[!benchmark]").
add_executable(turbojav_bench bench_simulate.cpp ${PROJECT_SOURCE_DIR}/tests/support/test_paths.cpp)
target_link_libraries(turbojav_bench PRIVATE turbojav::sim Catch2::Catch2)
target_include_directories(turbojav_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(turbojav_bench PRIVATE CATCH_CONFIG_ENABLE_BENCHMARKING
  TURBOJAV_TEST_PATH_DATA="${PROJECT_SOURCE_DIR}/data")

# The engine's numbers of the README table as JSON.
add_executable(turbojav_bench_table bench_table.cpp)
target_link_libraries(turbojav_bench_table PRIVATE turbojav::sim nlohmann_json::nlohmann_json)
target_compile_definitions(turbojav_bench_table PRIVATE
  TURBOJAV_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_options(turbojav_bench_table PRIVATE -Wall -Wextra)
target_include_directories(turbojav_bench_table PRIVATE ${PROJECT_SOURCE_DIR}/src)  # common/stats.hpp

# A plain OpenCV decode loop over a video, the yardstick of jav_track's frame rate.
if(TURBOJAV_WITH_TRACKER)
  find_package(OpenCV QUIET COMPONENTS core videoio)
  if(OpenCV_FOUND)
    add_executable(turbojav_decode_fps decode_fps.cpp)
    target_include_directories(turbojav_decode_fps PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(turbojav_decode_fps PRIVATE ${OpenCV_LIBS})
  endif()
endif()

# Per-throw Jacobian of the fit's outputs: forward differences (CVODE, Dopri5) against CVODES
# forward sensitivities and Dopri5 on the variational equations (benchmarks/jacobian_results.md).
# SUNDIALS::cvodes is linked before turbojav::sim: CVODE and CVODES export the same names and
# the CVODES copy must win for every CVode* call.
add_executable(bench_jacobian bench_jacobian.cpp)
target_link_libraries(bench_jacobian PRIVATE SUNDIALS::cvodes SUNDIALS::nvecserial
  SUNDIALS::sunnonlinsolfixedpoint turbojav::sim)
target_compile_definitions(bench_jacobian PRIVATE TURBOJAV_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_options(bench_jacobian PRIVATE -Wall -Wextra)
target_include_directories(bench_jacobian PRIVATE ${PROJECT_SOURCE_DIR}/src)  # dopri5_step.hpp, stats.hpp

# A second, independent footage renderer for trials of jav_track (#15; benchmarks/alt_render.cpp
# says what it draws and why it shares no code with src/tracker or jav_render). Built by
# benchmarks/tracker_looks.py --alt (target alt_render).
if(TURBOJAV_WITH_TRACKER)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio)
  if(OpenCV_FOUND)
    add_executable(alt_render alt_render.cpp)
    target_include_directories(alt_render PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(alt_render PRIVATE ${OpenCV_LIBS})
    target_compile_options(alt_render PRIVATE -Wall -Wextra)
  endif()
endif()
