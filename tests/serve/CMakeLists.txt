# `rigidsweep serve` (docs/SERVE.md): API tests (Python, urllib) and the browser end-to-end test
# (Debian's python3-selenium driving Debian's chromium through chromium-driver). Both need a CLI
# built with cpp-httplib; the browser test skips itself (77) without selenium, chromium,
# chromedriver or the 3-D view. Screenshots: ${CMAKE_CURRENT_BINARY_DIR}/artifacts.
if(TARGET test_serve)
  target_include_directories(test_serve PRIVATE ${PROJECT_SOURCE_DIR}/apps)
  target_link_libraries(test_serve PRIVATE nlohmann_json::nlohmann_json)
  if(TARGET rigidsweep_gmsh)  # the CAD session (classify_cad, preview_cad, sweep_cad)
    target_link_libraries(test_serve PRIVATE rigidsweep_gmsh)
  endif()
endif()
if(NOT TARGET rigidsweep_cli)
  return()
endif()
get_target_property(cli_defs rigidsweep_cli COMPILE_DEFINITIONS)
if(NOT "${cli_defs}" MATCHES "RIGIDSWEEP_HAVE_SERVE")
  return()
endif()
add_test(NAME serve.api
  COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/api_test.py --cli $<TARGET_FILE:rigidsweep_cli>
          --examples ${PROJECT_SOURCE_DIR}/examples --work ${CMAKE_CURRENT_BINARY_DIR}/api_work)
set_tests_properties(serve.api PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS cli)
# A settle whose deformation inverts quads answers an untangled state (Gmsh disk made at test time).
add_test(NAME serve.settle_untangle
  COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/settle_untangle_test.py --cli $<TARGET_FILE:rigidsweep_cli>
          --work ${CMAKE_CURRENT_BINARY_DIR}/settle_untangle_work)
set_tests_properties(serve.settle_untangle PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS cli)

add_test(NAME serve.e2e
  COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/e2e_test.py --cli $<TARGET_FILE:rigidsweep_cli>
          --source ${PROJECT_SOURCE_DIR} --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
set_tests_properties(serve.e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS cli RUN_SERIAL TRUE)
