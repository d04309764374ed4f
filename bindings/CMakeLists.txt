# turbojav_core: the pybind11 module (target turbojav_py). Python first, so pybind11 uses the
# interpreter chosen with -DPython_EXECUTABLE (the project's .venv) and FindPython's targets.
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
# Prefer the pybind11 installed for that interpreter (python/requirements.txt, or the isolated
# build environment of `pip install .`): Debian 12's pybind11 2.10 predates numpy 2 and builds
# arrays with wrong strides against it. The system package remains the fallback.
execute_process(COMMAND ${Python_EXECUTABLE} -m pybind11 --cmakedir
  OUTPUT_VARIABLE TURBOJAV_PYBIND11_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(TURBOJAV_PYBIND11_DIR AND NOT "${pybind11_DIR}" STREQUAL "${TURBOJAV_PYBIND11_DIR}")
  set(pybind11_DIR "${TURBOJAV_PYBIND11_DIR}" CACHE PATH "pybind11 of ${Python_EXECUTABLE}" FORCE)
endif()
find_package(pybind11 CONFIG REQUIRED HINTS ${TURBOJAV_PYBIND11_DIR})
if(pybind11_VERSION VERSION_LESS 2.12)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy; print(numpy.__version__)"
    OUTPUT_VARIABLE _turbojav_numpy OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_turbojav_numpy VERSION_GREATER_EQUAL 2)
    message(WARNING "pybind11 ${pybind11_VERSION} does not support numpy ${_turbojav_numpy}: "
      "install pybind11>=2.12 for ${Python_EXECUTABLE} (pip install -r python/requirements.txt); "
      "the Python module turbojav_core is not built")
    return()
  endif()
endif()

# One bind_*.cpp per area; an area is listed once its C++ API exists in turbojav_sim.
set(TURBOJAV_PY_SOURCES
  module.cpp
  bind_errors.cpp
  bind_model.cpp
  bind_simulate.cpp
  bind_aero_reduction.cpp
  bind_release.cpp
  bind_optimize.cpp
  bind_fit.cpp
  bind_analyze.cpp)
# No link-time optimisation of the module (pybind11's default in Release): the bindings are glue,
# the numerics live in turbojav::sim, and LTO put a 47 s single-threaded link at the build's end.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(turbojav_py MODULE ${TURBOJAV_PY_SOURCES})
set_target_properties(turbojav_py PROPERTIES OUTPUT_NAME turbojav_core)
target_link_libraries(turbojav_py PRIVATE turbojav::sim)
target_compile_definitions(turbojav_py PRIVATE TURBOJAV_VERSION="${PROJECT_VERSION}")
target_compile_options(turbojav_py PRIVATE -Wall -Wextra)
# track_video() when the OpenCV tracker is built (TURBOJAV_WITH_TRACKER).
if(TARGET turbojav_track)
  target_sources(turbojav_py PRIVATE bind_track.cpp)
  target_link_libraries(turbojav_py PRIVATE turbojav::track)
  target_compile_definitions(turbojav_py PRIVATE TURBOJAV_PY_WITH_TRACKER)
endif()

# pip install . (scikit-build-core): the module at the top of site-packages; the pure-Python
# package turbojav/ (wheel.packages in pyproject.toml) gets the bundled data the engine reads.
if(SKBUILD)
  install(TARGETS turbojav_py LIBRARY DESTINATION . COMPONENT python)
  install(FILES ${PROJECT_SOURCE_DIR}/data/aero_coefficients.csv ${PROJECT_SOURCE_DIR}/data/javelin.json
          DESTINATION turbojav/data COMPONENT python)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/campaign DESTINATION turbojav/data COMPONENT python)
  if(EXISTS ${PROJECT_SOURCE_DIR}/data/reduced)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/reduced DESTINATION turbojav/data COMPONENT python)
  endif()
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/turbojav_core.pyi DESTINATION . COMPONENT python)
endif()

# The Python tests (tests/python), one pytest run: CTest test `python` (label `python`). COST puts
# it first on a run without timing history (a fresh clone): it is the suite's longest job (70 s),
# and last in the queue it ran alone on one core. One run, not one per file: per file, each
# starts an interpreter, imports numpy and matplotlib and rebuilds its fixtures (measured on a
# clean clone, 2 idle cores: 174 s of CPU per file against 131 s as one run).
if(TURBOJAV_BUILD_TESTS AND TARGET turbojav_catch_main AND EXISTS ${PROJECT_SOURCE_DIR}/tests/python)
  set(_turbojav_py_env
    "PYTHONPATH=$<TARGET_FILE_DIR:turbojav_py>:${PROJECT_SOURCE_DIR}/python"
    "TURBOJAV_DATA_DIR=${PROJECT_SOURCE_DIR}/data" "TURBOJAV_JAV_SIM=$<TARGET_FILE:jav_sim>" "MPLBACKEND=Agg")
  if(TARGET jav_track)
    list(APPEND _turbojav_py_env "TURBOJAV_JAV_TRACK=$<TARGET_FILE:jav_track>")
  endif()
  add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
    ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python PROPERTIES LABELS python COST 1000 ENVIRONMENT "${_turbojav_py_env}")
endif()
# `pip install .` end to end (builds a second copy of the module: slow, excluded by test.sh).
if(TURBOJAV_BUILD_TESTS AND EXISTS ${PROJECT_SOURCE_DIR}/tests/python/pip_install_check.py)
  add_test(NAME python_pip_install COMMAND ${Python_EXECUTABLE}
    ${PROJECT_SOURCE_DIR}/tests/python/pip_install_check.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:jav_sim>)
  set_tests_properties(python_pip_install PROPERTIES LABELS slow TIMEOUT 1800)
endif()
