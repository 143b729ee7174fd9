# Tests of the Python module (python/), run with RIGIDSWEEP_PYTHON (/usr/bin/python3):
#  - python.<file>: each tests/python/test_*.py (unittest), comparing with the built CLI;
#  - python.example.<name>: each examples/python/*.py, run as a user would (exit 77: skipped).
if(NOT TARGET rigidsweep_python)
  return()
endif()
set(RIGIDSWEEP_PY_ENV
  PYTHONPATH=${PROJECT_BINARY_DIR}/python
  PYTHONDONTWRITEBYTECODE=1
  RIGIDSWEEP_CLI=$<TARGET_FILE:rigidsweep_cli>
  RIGIDSWEEP_EXAMPLES=${PROJECT_SOURCE_DIR}/examples)

file(GLOB py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(script IN LISTS py_tests)
  get_filename_component(stem ${script} NAME_WE)
  string(REGEX REPLACE "^test_" "" name ${stem})
  add_test(NAME python.${name} COMMAND ${RIGIDSWEEP_PYTHON} -B ${script}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${RIGIDSWEEP_PY_ENV}" TIMEOUT 600
    LABELS python)
endforeach()

file(GLOB py_examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.py)
foreach(script IN LISTS py_examples)
  get_filename_component(stem ${script} NAME_WE)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/examples/${stem})
  file(MAKE_DIRECTORY ${out})
  add_test(NAME python.example.${stem} COMMAND ${RIGIDSWEEP_PYTHON} -B ${script} ${out})
  set_tests_properties(python.example.${stem} PROPERTIES ENVIRONMENT "${RIGIDSWEEP_PY_ENV}" TIMEOUT 300
    SKIP_RETURN_CODE 77 LABELS python)
endforeach()
