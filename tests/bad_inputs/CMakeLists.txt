# The bad-input catalogue (docs/RELIABILITY.md): every case of cases.json becomes the ctest test
# bad_inputs.<id>, run against the built CLI by run_catalogue.py; bad_inputs.catalogue checks the
# catalogue itself (unique ids, every item of issue 5 covered).
if(NOT TARGET rigidsweep_cli)
  return()
endif()
set(catalogue ${CMAKE_CURRENT_SOURCE_DIR}/cases.json)
set(runner ${CMAKE_CURRENT_SOURCE_DIR}/run_catalogue.py)
# Re-configure when the catalogue or its runner changes, so new cases are registered.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${catalogue} ${runner})
execute_process(
  COMMAND ${RIGIDSWEEP_PYTHON} ${runner} --cli none --examples none --list
  OUTPUT_VARIABLE cases RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(WARNING "${runner} --list failed (${rc}); the bad-input catalogue is not registered")
  return()
endif()
string(REPLACE "\n" ";" cases "${cases}")
foreach(c IN LISTS cases)
  add_test(NAME bad_inputs.${c}
    COMMAND ${RIGIDSWEEP_PYTHON} ${runner} --cli $<TARGET_FILE:rigidsweep_cli>
            --examples ${PROJECT_SOURCE_DIR}/examples ${c})
  set_tests_properties(bad_inputs.${c} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS bad_inputs)
endforeach()
