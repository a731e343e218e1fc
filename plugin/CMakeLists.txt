# plugin/: everything that thinks. limbwave::core depends on Eigen and FCL only.
add_library(limbwave_core STATIC
  src/limb.cpp
  src/scenario.cpp
  src/lattice.cpp
  src/geometry2d.cpp
  src/extended.cpp
  src/analytic.cpp
  src/wave.cpp
  src/gcm.cpp
  src/wave_kernel.cpp
)
add_library(limbwave::core ALIAS limbwave_core)
set_target_properties(limbwave_core PROPERTIES OUTPUT_NAME limbwave_core POSITION_INDEPENDENT_CODE ON
                                               EXPORT_NAME core)
target_include_directories(limbwave_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(limbwave_core PUBLIC Eigen3::Eigen fcl PRIVATE $<BUILD_INTERFACE:limbwave_flags>)
target_compile_features(limbwave_core PUBLIC cxx_std_20)

install(TARGETS limbwave_core EXPORT limbwaveTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The Scenario as JSON (SI, radians): how a scene crosses the controller plugin C ABI.
add_library(limbwave_scenario_json STATIC src/scenario_json.cpp)
add_library(limbwave::scenario_json ALIAS limbwave_scenario_json)
set_target_properties(limbwave_scenario_json PROPERTIES OUTPUT_NAME limbwave_scenario_json
                                                        POSITION_INDEPENDENT_CODE ON EXPORT_NAME scenario_json)
target_link_libraries(limbwave_scenario_json PUBLIC limbwave::core nlohmann_json::nlohmann_json
                                             PRIVATE $<BUILD_INTERFACE:limbwave_flags>)
install(TARGETS limbwave_scenario_json EXPORT limbwaveTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/limbwave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The wave kernel: -O3 to vectorise loops of unknown trip count, -fno-trapping-math so the snap
# selects if-convert; neither changes a computed value (tests/test_gcm.cpp checks bit-identity).
set_source_files_properties(src/wave_kernel.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math")
