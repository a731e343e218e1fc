# sim/: everything that moves. Adds Bullet, OpenCV, yaml-cpp and the limbwave command.
add_library(limbwave_sim STATIC
  src/scenario_io.cpp
  src/scenario_checks.cpp
  src/world.cpp
  src/npy.cpp
  src/render.cpp
  src/plugin_host.cpp
  src/trial.cpp
  src/rollout.cpp
  src/suite.cpp
  src/campaign.cpp
  src/campaign_chart.cpp
  src/campaign_summary.cpp
  src/trials_csv.cpp
  src/report.cpp
)
add_library(limbwave::sim ALIAS limbwave_sim)
set_target_properties(limbwave_sim PROPERTIES OUTPUT_NAME limbwave_sim POSITION_INDEPENDENT_CODE ON EXPORT_NAME sim)
target_include_directories(limbwave_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(limbwave_sim
  PUBLIC limbwave::core limbwave::scenario_json PkgConfig::BULLET opencv_core opencv_imgproc opencv_imgcodecs
         opencv_videoio yaml-cpp Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE $<BUILD_INTERFACE:limbwave_flags>)
target_compile_definitions(limbwave_sim PRIVATE
  LIMBWAVE_VERSION="${PROJECT_VERSION}"
  LIMBWAVE_PLUGIN_BUILD_DIR="${LIMBWAVE_PLUGIN_BUILD_DIR}"
  LIMBWAVE_PLUGIN_INSTALL_DIR="${CMAKE_INSTALL_PREFIX}/${LIMBWAVE_PLUGIN_INSTALL_DIR}"
  LIMBWAVE_ASSETS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/assets"
  LIMBWAVE_ASSETS_INSTALL_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/limbwave/assets")

add_executable(limbwave
  app/main.cpp
  app/cmd_validate.cpp
  app/cmd_map.cpp
  app/cmd_run.cpp
  app/cmd_bench.cpp
  app/cmd_controllers.cpp
)
target_link_libraries(limbwave PRIVATE limbwave::sim CLI11::CLI11 limbwave_flags)
# The command finds its controllers next to it; build them with it.
get_property(_ctrls GLOBAL PROPERTY LIMBWAVE_CONTROLLERS)
add_dependencies(limbwave ${_ctrls})
target_compile_definitions(limbwave PRIVATE LIMBWAVE_VERSION="${PROJECT_VERSION}")
set_target_properties(limbwave PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

install(TARGETS limbwave_sim EXPORT limbwaveSimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS limbwave RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/limbwave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# ---- the `limbwave` Python module (pybind11; optional: Debian's pybind11-dev, python3-dev, python3-numpy) ----
# Built into <build>/python: PYTHONPATH=<build>/python python3 -c 'import limbwave'.
if(LIMBWAVE_PYTHON)
  # Debian's interpreter first (a pyenv shim ahead in PATH would lack Debian's NumPy).
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  find_package(pybind11 CONFIG)
  if(Python3_FOUND AND pybind11_FOUND)
    pybind11_add_module(limbwave_python MODULE NO_EXTRAS python/limbwave_py.cpp)  # NO_EXTRAS: no LTO, no strip
    set_target_properties(limbwave_python PROPERTIES OUTPUT_NAME limbwave LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
    target_link_libraries(limbwave_python PRIVATE limbwave::sim limbwave::scenario_json limbwave_flags)
    target_compile_definitions(limbwave_python PRIVATE LIMBWAVE_VERSION="${PROJECT_VERSION}")
    add_dependencies(limbwave_python limbwave)  # trials load the controller plugins
    set(LIMBWAVE_PYTHON_SITE lib/python3/dist-packages CACHE STRING "Where the Python module installs, under the prefix")
    install(TARGETS limbwave_python LIBRARY DESTINATION ${LIMBWAVE_PYTHON_SITE})
    set(LIMBWAVE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)  # tests/ runs the module with it
  else()
    message(STATUS "limbwave: no Python module (pybind11-dev, python3-dev or python3-numpy missing)")
  endif()
endif()
