# rigidsweep-mpi end to end (docs/MPI.md): mpi_test.py's cases, label mpi. Without MPI (or the Gmsh
# module) rigidsweep-mpi is not built and one skipped entry says so.
if(TARGET rigidsweep_mpi)
  execute_process(COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.py --list
    OUTPUT_VARIABLE cases RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT rc EQUAL 0)
    message(WARNING "tests/mpi/mpi_test.py --list failed (${rc}); the mpi tests are not registered")
    return()
  endif()
  string(REPLACE "\n" ";" cases "${cases}")
  foreach(c IN LISTS cases)
    add_test(NAME mpi.mpi_test.${c}
      COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.py --mpi $<TARGET_FILE:rigidsweep_mpi>
              --cli $<TARGET_FILE:rigidsweep_cli> --examples ${PROJECT_SOURCE_DIR}/examples ${c})
    # mpirun -np 4 on 2 cores: not beside other mpi cases (RUN_SERIAL within the label's runs).
    set_tests_properties(mpi.mpi_test.${c} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS mpi
      RESOURCE_LOCK mpirun)
  endforeach()
else()
  add_test(NAME mpi.disabled COMMAND ${CMAKE_COMMAND} -E echo "rigidsweep-mpi is not built (RIGIDSWEEP_WITH_MPI, MPI, Gmsh): skipped")
  set_tests_properties(mpi.disabled PROPERTIES LABELS mpi SKIP_REGULAR_EXPRESSION "skipped")
endif()
