# cmake --install: headers, libraries (exported as turbojav::model, turbojav::sim,
# turbojav::track), the apps, the bundled data (share/turbojav/data) and the CMake package
# (lib/cmake/turbojav: turbojavConfig.cmake, version file, turbojavTargets.cmake).
# tests/consumer/ is a project of a few lines built against such an installed tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(TURBOJAV_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/turbojav)
set(TURBOJAV_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/turbojav/data)

set_target_properties(turbojav_model PROPERTIES EXPORT_NAME model)
set_target_properties(turbojav_sim PROPERTIES EXPORT_NAME sim)
set(_turbojav_targets turbojav_model turbojav_sim)
set(TURBOJAV_INSTALL_WITH_TRACKER OFF)
if(TARGET turbojav_track)
  set_target_properties(turbojav_track PROPERTIES EXPORT_NAME track)
  list(APPEND _turbojav_targets turbojav_track)
  set(TURBOJAV_INSTALL_WITH_TRACKER ON)
endif()

install(TARGETS ${_turbojav_targets} EXPORT turbojavTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/turbojav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  COMPONENT dev FILES_MATCHING PATTERN "*.hpp")
foreach(_app jav_sim jav_track jav_render)
  if(TARGET ${_app})
    install(TARGETS ${_app} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT apps)
  endif()
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${TURBOJAV_INSTALL_DATADIR}
  COMPONENT data)

install(EXPORT turbojavTargets NAMESPACE turbojav:: DESTINATION ${TURBOJAV_INSTALL_CMAKEDIR}
  COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/turbojavConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/turbojavConfig.cmake
  INSTALL_DESTINATION ${TURBOJAV_INSTALL_CMAKEDIR}
  PATH_VARS TURBOJAV_INSTALL_DATADIR)
# 0.x: a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/turbojavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/turbojavConfig.cmake
  ${PROJECT_BINARY_DIR}/cmake/turbojavConfigVersion.cmake
  DESTINATION ${TURBOJAV_INSTALL_CMAKEDIR} COMPONENT dev)
