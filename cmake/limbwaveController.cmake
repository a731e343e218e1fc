# limbwave_add_controller(NAME SOURCES src.cpp... [DEFINES D...] [OUTPUT_DIRECTORY dir])
#
# Builds a controller plugin that `limbwave run|bench --controller NAME` can load: a shared module
# named limbwave-NAME.so (the file name is how a name is found), linked to limbwave::core and
# limbwave::scenario_json (what controller_sdk.hpp needs), with hidden symbols except the one
# entry point LIMBWAVE_EXPORT_CONTROLLER defines. It goes into OUTPUT_DIRECTORY (default
# ${CMAKE_BINARY_DIR}/plugins): put that folder in LIMBWAVE_PLUGIN_PATH, or pass the .so's path
# as --controller. The target is named limbwave-NAME.
#
# The class a plugin exports derives from limbwave::sdk::Controller and has the constructor
#   Class(const limbwave::Scenario& scene, const char* config_json)
# (throw limbwave::sdk::BadInput for a bad config), and
#   LIMBWAVE_EXPORT_CONTROLLER(Class, "NAME", "one-line description", dof)
# exports it; see limbwave/controller_sdk.hpp.
function(limbwave_add_controller name)
  cmake_parse_arguments(C "" "OUTPUT_DIRECTORY" "SOURCES;DEFINES" ${ARGN})
  if(NOT C_SOURCES)
    message(FATAL_ERROR "limbwave_add_controller(${name}): give SOURCES")
  endif()
  if(NOT name MATCHES "^[A-Za-z0-9][A-Za-z0-9_.@-]*$")
    message(FATAL_ERROR "limbwave_add_controller(${name}): a controller name is letters, digits and _ . @ - only")
  endif()
  if(NOT C_OUTPUT_DIRECTORY)
    set(C_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/plugins)
  endif()
  add_library(limbwave-${name} MODULE ${C_SOURCES})
  target_link_libraries(limbwave-${name} PRIVATE limbwave::core limbwave::scenario_json)
  target_compile_definitions(limbwave-${name} PRIVATE ${C_DEFINES})
  target_compile_features(limbwave-${name} PRIVATE cxx_std_20)
  set_target_properties(limbwave-${name} PROPERTIES PREFIX "" OUTPUT_NAME limbwave-${name}
                                                    LIBRARY_OUTPUT_DIRECTORY ${C_OUTPUT_DIRECTORY}
                                                    POSITION_INDEPENDENT_CODE ON
                                                    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()
