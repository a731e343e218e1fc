find_package(GTest REQUIRED)
include(GoogleTest)

# limbwave_test(<name> SOURCES ... LIBS ...): one executable per file, discovered by ctest.
function(limbwave_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main limbwave_flags)
  target_compile_definitions(${name} PRIVATE LIMBWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             LIMBWAVE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(labels unit)
  if(T_LABELS)
    set(labels ${T_LABELS})
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()

limbwave_test(test_limb SOURCES test_limb.cpp LIBS limbwave::core)
limbwave_test(test_lattice SOURCES test_lattice.cpp LIBS limbwave::core)
limbwave_test(test_analytic SOURCES test_analytic.cpp LIBS limbwave::core)
limbwave_test(test_scenario_io SOURCES test_scenario_io.cpp LIBS limbwave::sim)
add_dependencies(test_scenario_io limbwave)  # the test runs the built `limbwave validate`
limbwave_test(test_scenario_json SOURCES test_scenario_json.cpp LIBS limbwave::scenario_json limbwave::sim)
limbwave_test(test_world SOURCES test_world.cpp LIBS limbwave::sim)
limbwave_test(test_limb_dynamics SOURCES test_limb_dynamics.cpp LIBS limbwave::sim)
limbwave_test(test_rollout SOURCES test_rollout.cpp LIBS limbwave::sim)
limbwave_test(test_object_contacts SOURCES test_object_contacts.cpp LIBS limbwave::sim)

# The installed package works for a project of its own (find_package(limbwave)).
add_test(NAME consumer_build
         COMMAND ${CMAKE_COMMAND} -D BIN=${PROJECT_BINARY_DIR} -D SRC=${PROJECT_SOURCE_DIR}
                 -D WORK=${PROJECT_BINARY_DIR}/consumer-check -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(consumer_build PROPERTIES LABELS "unit;install" TIMEOUT 600 RUN_SERIAL TRUE)
limbwave_test(test_wave SOURCES test_wave.cpp LIBS limbwave::core)
limbwave_test(test_gcm SOURCES test_gcm.cpp LIBS limbwave::core)
limbwave_test(test_extended SOURCES test_extended.cpp LIBS limbwave::core)
limbwave_test(test_trial SOURCES test_trial.cpp LIBS limbwave::sim)
add_dependencies(test_trial limbwave)  # runs `limbwave run` and loads the controller plugins
# The oracle's search is compiled into the test too (it lives beside its plugin, not in a library).
limbwave_test(test_oracle SOURCES test_oracle.cpp ${PROJECT_SOURCE_DIR}/plugin/controllers/oracle/oracle_search.cpp
              LIBS limbwave::sim)
add_dependencies(test_oracle limbwave)  # runs trials with the oracle plugin
limbwave_test(test_kalman SOURCES test_kalman.cpp LIBS limbwave::core)
limbwave_test(test_prediction SOURCES test_prediction.cpp LIBS limbwave::core)
limbwave_test(test_suite SOURCES test_suite.cpp LIBS limbwave::sim)
add_dependencies(test_suite limbwave)  # runs `limbwave validate` on suite files
target_include_directories(test_suite PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)  # portable_rng.hpp
limbwave_test(test_bench SOURCES test_bench.cpp LIBS limbwave::sim)
add_dependencies(test_bench limbwave)  # runs `limbwave bench` (and its controller plugins)
limbwave_test(test_baselines SOURCES test_baselines.cpp LIBS limbwave::sim)
add_dependencies(test_baselines limbwave)  # loads the pf-* controller plugins
# The fuzz bodies (tests/fuzz/body_*.hpp) on every kept regression input and seed: the config body
# creates the gcm-h2 controller through its C ABI, so that controller's source is compiled in.
set(LIMBWAVE_GCM_H2_SOURCE ${PROJECT_SOURCE_DIR}/plugin/controllers/gcm/gcm_controller.cpp)
limbwave_test(test_fuzz_replay SOURCES test_fuzz_replay.cpp ${LIMBWAVE_GCM_H2_SOURCE} LIBS limbwave::sim)
target_include_directories(test_fuzz_replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_fuzz_replay PRIVATE LIMBWAVE_GCM_SPACE=2)

# The fuzz dictionary follows the schema: tests/fuzz/make_dict.py regenerates it from the sources.
find_program(LIMBWAVE_PYTHON3 python3)
if(LIMBWAVE_PYTHON3)
  add_test(NAME fuzz_dict_is_current COMMAND ${LIMBWAVE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/make_dict.py --check)
  set_tests_properties(fuzz_dict_is_current PROPERTIES LABELS unit)
endif()

# libFuzzer targets, one per body (clang only): see tests/fuzz/README.md.
if(LIMBWAVE_FUZZ)
  foreach(t scenario suite set config csv)
    add_executable(fuzz_${t} fuzz/fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE limbwave::sim limbwave_flags)
    target_compile_definitions(fuzz_${t} PRIVATE LIMBWAVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
  target_sources(fuzz_config PRIVATE ${LIMBWAVE_GCM_H2_SOURCE})
  target_compile_definitions(fuzz_config PRIVATE LIMBWAVE_GCM_SPACE=2)
endif()

# Catch-rate regressions: a seeded subset of the evaluation suites against the full campaign.
limbwave_test(test_regression SOURCES test_regression.cpp LIBS limbwave::sim LABELS regression)
add_dependencies(test_regression limbwave)
set_tests_properties(${test_regression_TESTS} PROPERTIES TIMEOUT 900)

# The Python module, when it was built (sim/CMakeLists.txt: LIMBWAVE_PYTHON).
if(TARGET limbwave_python)
  add_test(NAME python_module COMMAND ${LIMBWAVE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_limbwave.py)
  set_tests_properties(python_module PROPERTIES LABELS unit
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;LIMBWAVE_SOURCE_DIR=${PROJECT_SOURCE_DIR};LIMBWAVE_BIN=${PROJECT_BINARY_DIR}/bin/limbwave")
endif()
