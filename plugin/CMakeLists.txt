# plugin/: everything that thinks. limbwave::core depends on Eigen and FCL only.
add_library(limbwave_core STATIC
  src/limb.cpp
  src/limb_dynamics.cpp
  src/scenario.cpp
  src/lattice.cpp
  src/geometry2d.cpp
  src/extended.cpp
  src/analytic.cpp
  src/wave.cpp
  src/gcm.cpp
  src/wave_build.cpp
  src/descent.cpp
  src/waiting.cpp
  src/wave_kernel.cpp
  src/kalman.cpp
  src/prediction.cpp
  src/object_contacts.cpp
)
add_library(limbwave::core ALIAS limbwave_core)
set_target_properties(limbwave_core PROPERTIES OUTPUT_NAME limbwave_core POSITION_INDEPENDENT_CODE ON
                                               EXPORT_NAME core)
target_include_directories(limbwave_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(limbwave_core PUBLIC Eigen3::Eigen fcl PRIVATE $<BUILD_INTERFACE:limbwave_flags>)
target_compile_features(limbwave_core PUBLIC cxx_std_20)

install(TARGETS limbwave_core EXPORT limbwaveCoreTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The Scenario as JSON (SI, radians): how a scene crosses the controller plugin C ABI.
add_library(limbwave_scenario_json STATIC src/scenario_json.cpp)
add_library(limbwave::scenario_json ALIAS limbwave_scenario_json)
set_target_properties(limbwave_scenario_json PROPERTIES OUTPUT_NAME limbwave_scenario_json
                                                        POSITION_INDEPENDENT_CODE ON EXPORT_NAME scenario_json)
target_link_libraries(limbwave_scenario_json PUBLIC limbwave::core nlohmann_json::nlohmann_json
                                             PRIVATE $<BUILD_INTERFACE:limbwave_flags>)
install(TARGETS limbwave_scenario_json EXPORT limbwaveCoreTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/limbwave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The wave kernel: -O3 and -fno-trapping-math let the portable loop vectorise its selects; neither
# changes a computed value. -ffp-contract=off: with a target that has FMA (an AVX-512 kernel was
# tried) GCC fuses the intrinsics' multiply and add, which rounds once where the reference rounds
# twice (tests/test_gcm.cpp checks that every kernel gives the reference's bits).
set_source_files_properties(src/wave_kernel.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-ffp-contract=off")

# ---- controller plugins: shared libraries named limbwave-<name>.so in <build>/plugins ----
function(limbwave_controller name)
  cmake_parse_arguments(C "TEST_ONLY" "" "SOURCES;DEFINES" ${ARGN})
  add_library(ctrl_${name} MODULE ${C_SOURCES})
  target_link_libraries(ctrl_${name} PRIVATE limbwave::core limbwave::scenario_json limbwave_flags)
  target_compile_definitions(ctrl_${name} PRIVATE ${C_DEFINES})
  set_target_properties(ctrl_${name} PROPERTIES PREFIX "" OUTPUT_NAME limbwave-${name}
                                                LIBRARY_OUTPUT_DIRECTORY ${LIMBWAVE_PLUGIN_BUILD_DIR}
                                                CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(NOT C_TEST_ONLY)
    install(TARGETS ctrl_${name} LIBRARY DESTINATION ${LIMBWAVE_PLUGIN_INSTALL_DIR})
  endif()
  set_property(GLOBAL APPEND PROPERTY LIMBWAVE_CONTROLLERS ctrl_${name})
endfunction()

limbwave_controller(gcm-h3 SOURCES controllers/gcm/gcm_controller.cpp DEFINES LIMBWAVE_GCM_SPACE=3)
limbwave_controller(gcm-h2 SOURCES controllers/gcm/gcm_controller.cpp DEFINES LIMBWAVE_GCM_SPACE=2)
limbwave_controller(gcm-h4 SOURCES controllers/gcm/gcm_controller.cpp DEFINES LIMBWAVE_GCM_SPACE=4)

# Test plugins (built into the plugin folder so tests load them by name; never installed).
limbwave_controller(test-hold TEST_ONLY SOURCES controllers/testing/hold.cpp)
limbwave_controller(test-wrong-abi TEST_ONLY SOURCES controllers/testing/wrong_abi.cpp)
limbwave_controller(test-faulty TEST_ONLY SOURCES controllers/testing/faulty.cpp)
limbwave_controller(test-abi3 TEST_ONLY SOURCES controllers/testing/abi3.cpp)

# Potential-field baselines (one source, three fields; see controllers/pf/pf_field.hpp).
limbwave_controller(pf-khatib SOURCES controllers/pf/pf_controller.cpp DEFINES LIMBWAVE_PF_KIND=0)
limbwave_controller(pf-intercept SOURCES controllers/pf/pf_controller.cpp DEFINES LIMBWAVE_PF_KIND=1)
limbwave_controller(pf-dynamic SOURCES controllers/pf/pf_controller.cpp DEFINES LIMBWAVE_PF_KIND=2)
limbwave_controller(oracle SOURCES controllers/oracle/oracle_controller.cpp controllers/oracle/oracle_search.cpp)

# A controller in Python (the `python` plugin embeds the interpreter; optional like the module).
if(LIMBWAVE_PYTHON)
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Embed)
  find_package(pybind11 CONFIG)
  if(Python3_Development.Embed_FOUND AND pybind11_FOUND)
    limbwave_controller(python SOURCES controllers/python/python_controller.cpp)
    target_link_libraries(ctrl_python PRIVATE pybind11::embed ${CMAKE_DL_LIBS})
  endif()
endif()
