# turbojav_sim: simulation, fitting, residuals, I/O. SUNDIALS and NLopt stay PRIVATE.
file(GLOB TURBOJAV_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(turbojav_sim STATIC ${TURBOJAV_SIM_SOURCES})
add_library(turbojav::sim ALIAS turbojav_sim)
target_link_libraries(turbojav_sim
  PUBLIC turbojav::model Threads::Threads
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunnonlinsolfixedpoint NLopt::nlopt
          nlohmann_json::nlohmann_json)
target_compile_definitions(turbojav_sim PRIVATE
  TURBOJAV_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_compile_options(turbojav_sim PRIVATE -Wall -Wextra)

if(TURBOJAV_WITH_TRACKER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tracker/CMakeLists.txt)
  add_subdirectory(tracker)
endif()
