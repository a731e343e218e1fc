# The package as an outsider uses it, from the install and from the build tree:
#   1. installs the build tree into a scratch prefix;
#   2. builds tests/consumer (core + sim) against the install, and against the build tree
#      (-Dlimbwave_DIR=<build>), and runs it;
#   3. builds tests/consumer/plugin (a controller plugin, core only, limbwave_add_controller) both
#      ways and runs a trial with each through `limbwave run`.
# -D BIN=<build dir> -D SRC=<source dir> -D WORK=<scratch dir>
file(REMOVE_RECURSE "${WORK}")
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(rc)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
run("installing" ${CMAKE_COMMAND} --install "${BIN}" --prefix "${WORK}/prefix")
foreach(how IN ITEMS install build-tree)
  if(how STREQUAL "install")
    set(find -DCMAKE_PREFIX_PATH=${WORK}/prefix)
    set(limbwave ${WORK}/prefix/bin/limbwave)
  else()
    set(find -Dlimbwave_DIR=${BIN})
    set(limbwave ${BIN}/bin/limbwave)
  endif()
  run("configuring the consumer against the ${how}" ${CMAKE_COMMAND} -S "${SRC}/tests/consumer" -B "${WORK}/${how}/app"
      ${find} -DCMAKE_BUILD_TYPE=Release)
  run("building the consumer against the ${how}" ${CMAKE_COMMAND} --build "${WORK}/${how}/app")
  run("the consumer built against the ${how}" "${WORK}/${how}/app/consumer")
  run("configuring the plugin against the ${how}" ${CMAKE_COMMAND} -S "${SRC}/tests/consumer/plugin"
      -B "${WORK}/${how}/plugin" ${find} -DCMAKE_BUILD_TYPE=Release)
  run("building the plugin against the ${how}" ${CMAKE_COMMAND} --build "${WORK}/${how}/plugin")
  set(so "${WORK}/${how}/plugin/plugins/limbwave-consumer-hold.so")
  if(NOT EXISTS "${so}")
    message(FATAL_ERROR "limbwave_add_controller did not make ${so}")
  endif()
  # By path, and by name through LIMBWAVE_PLUGIN_PATH.
  run("a trial with the plugin built against the ${how}" "${limbwave}" run
      --scenario "${SRC}/assets/scenarios/fig2_falling_ball.yaml" --controller "${so}")
  if(NOT last_output MATCHES "fig2_falling_ball / consumer-hold")
    message(FATAL_ERROR "the trial did not name the plugin:\n${last_output}")
  endif()
  run("a trial with the plugin by name (${how})" ${CMAKE_COMMAND} -E env "LIMBWAVE_PLUGIN_PATH=${WORK}/${how}/plugin/plugins"
      "${limbwave}" run --scenario "${SRC}/assets/scenarios/fig2_falling_ball.yaml" --controller consumer-hold)
endforeach()
file(REMOVE_RECURSE "${WORK}")
