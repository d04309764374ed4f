# Fuzzing of every parser a user's file reaches (see fuzz_targets.hpp).
#  - turbojav_fuzz: seeded random-mutation driver, any compiler; ctest runs each target on its
#    seed corpus plus a bounded number of mutated inputs (label "fuzz").
#  - TURBOJAV_LIBFUZZER=ON with clang: one libFuzzer executable per target,
#    turbojav_libfuzz_<target> (coverage-guided, for long runs; see the README).
option(TURBOJAV_LIBFUZZER "Build libFuzzer targets (needs clang and libclang-rt)" OFF)

set(TURBOJAV_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
add_library(turbojav_fuzz_targets STATIC fuzz_targets.cpp)
target_include_directories(turbojav_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(turbojav_fuzz_targets PUBLIC turbojav::sim)
set(TURBOJAV_FUZZ_NAMES aero_csv wind_tunnel_csv track_csv campaign javelin_json air_json model_json)
if(TARGET turbojav_track)
  target_link_libraries(turbojav_fuzz_targets PUBLIC turbojav_track)
  target_compile_definitions(turbojav_fuzz_targets PRIVATE TURBOJAV_FUZZ_WITH_TRACKER)
  list(APPEND TURBOJAV_FUZZ_NAMES calibration_json video)
endif()

add_executable(turbojav_fuzz fuzz_driver.cpp)
target_link_libraries(turbojav_fuzz PRIVATE turbojav_fuzz_targets)

foreach(name ${TURBOJAV_FUZZ_NAMES})
  set(seeds ${TURBOJAV_FUZZ_CORPUS}/${name})
  if(name STREQUAL "video")
    # The seed is the bundled sample clip (96 kB); the corpus folder holds past findings only.
    set(seeds ${PROJECT_SOURCE_DIR}/data/footage/sample_release.mp4)
    if(EXISTS ${TURBOJAV_FUZZ_CORPUS}/video)
      list(APPEND seeds ${TURBOJAV_FUZZ_CORPUS}/video)
    endif()
  endif()
  add_test(NAME fuzz:${name} COMMAND turbojav_fuzz ${name} --seed 1 --max-seconds 120 ${seeds})
  set_tests_properties(fuzz:${name} PROPERTIES LABELS fuzz TIMEOUT 300
    ENVIRONMENT "TURBOJAV_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
endforeach()

if(TURBOJAV_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TURBOJAV_LIBFUZZER needs clang (CXX=clang++)")
  endif()
  # Coverage instrumentation of the code under test.
  foreach(lib turbojav_sim turbojav_track turbojav_fuzz_targets)
    if(TARGET ${lib})
      target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
    endif()
  endforeach()
  foreach(name ${TURBOJAV_FUZZ_NAMES})
    add_executable(turbojav_libfuzz_${name} libfuzzer_entry.cpp)
    target_compile_definitions(turbojav_libfuzz_${name} PRIVATE TURBOJAV_FUZZ_TARGET_NAME="${name}")
    target_compile_options(turbojav_libfuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(turbojav_libfuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(turbojav_libfuzz_${name} PRIVATE turbojav_fuzz_targets)
  endforeach()
endif()
