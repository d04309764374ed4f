# turbojav_sim: simulation, fitting, residuals, I/O. SUNDIALS and NLopt stay PRIVATE.
# One folder per pipeline stage (README "Layout"); tracker/ is its own library below.
set(TURBOJAV_SIM_DOMAINS integrate io tunnel throws loop optimize)
set(TURBOJAV_SIM_SOURCES)
foreach(_d ${TURBOJAV_SIM_DOMAINS})
  file(GLOB _s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/*.cpp)
  list(APPEND TURBOJAV_SIM_SOURCES ${_s})
endforeach()
add_library(turbojav_sim STATIC ${TURBOJAV_SIM_SOURCES})
add_library(turbojav::sim ALIAS turbojav_sim)
target_link_libraries(turbojav_sim
  PUBLIC turbojav::model Threads::Threads
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunnonlinsolfixedpoint NLopt::nlopt
          nlohmann_json::nlohmann_json)
# Only data_dir.cpp knows the source tree's data folder and the configured install prefix (a
# per-file define keeps the other objects' command lines free of absolute paths, so ccache can
# share them between checkouts).
include(GNUInstallDirs)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/data_dir.cpp PROPERTIES
  COMPILE_DEFINITIONS "TURBOJAV_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/data\";TURBOJAV_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/turbojav/data\"")
# Private headers are included by their domain path, e.g. "integrate/dopri5_tableau.hpp".
target_include_directories(turbojav_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(turbojav_sim PRIVATE -Wall -Wextra)

if(TURBOJAV_WITH_TRACKER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tracker/CMakeLists.txt)
  add_subdirectory(tracker)
endif()
