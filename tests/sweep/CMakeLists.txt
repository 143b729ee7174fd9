# The sweep CLI end to end: outputs read back by Gmsh's and meshio's own readers.
if(TARGET rigidsweep_cli)
  add_test(NAME sweep.cli_roundtrip
    COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_sweep_cli.py
            $<TARGET_FILE:rigidsweep_cli> ${PROJECT_SOURCE_DIR}/examples ${CMAKE_CURRENT_BINARY_DIR}/cli_roundtrip)
  set_tests_properties(sweep.cli_roundtrip PROPERTIES TIMEOUT 300)
endif()

# Issue 15's quality cases (examples/quality): thresholds, ceilings, sliding boundary nodes; one
# ctest entry sweep.quality.<case> per case that quality_cases_test.py --list names.
if(TARGET rigidsweep_cli)
  execute_process(
    COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/quality_cases_test.py --cli none
            --examples ${PROJECT_SOURCE_DIR}/examples/quality --list
    OUTPUT_VARIABLE quality_cases RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(rc EQUAL 0)
    string(REPLACE "\n" ";" quality_cases "${quality_cases}")
    foreach(c IN LISTS quality_cases)
      add_test(NAME sweep.quality.${c}
        COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/quality_cases_test.py
                --cli $<TARGET_FILE:rigidsweep_cli> --examples ${PROJECT_SOURCE_DIR}/examples/quality ${c})
      # disk_star takes 2 min under the address sanitizer on a quiet machine: room for a loaded one.
      set_tests_properties(sweep.quality.${c} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS cli)
    endforeach()
  else()
    message(WARNING "quality_cases_test.py --list failed (${rc}); its tests are not registered")
  endif()
endif()

# Second-order hexes (hex20 / hex27) read back by Gmsh and meshio: sweep.second_order.<case>.
if(TARGET rigidsweep_cli)
  foreach(c IN ITEMS disk_square_hex20 disk_square_hex27 revolve_hex20 revolve_hex27 guide_hex27 cad_cylinder_hex20
                     cad_revolve_hex27)
    add_test(NAME sweep.second_order.${c}
      COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/second_order_readback.py
              --cli $<TARGET_FILE:rigidsweep_cli> --examples ${PROJECT_SOURCE_DIR}/examples ${c})
    set_tests_properties(sweep.second_order.${c} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS cli)
  endforeach()
endif()

# The streamed sweep (issue 18, docs/SWEEP.md "Streaming"): binaries of their own, since they need
# the writers (io) and the spec reader (config) beside the sweep. stream_memory is the 20M-hex run
# through the CLI, labelled `heavy` (the asan preset skips that label).
if(TARGET rigidsweep_cli)
  foreach(t IN ITEMS stream stream_memory)
    add_executable(test_sweep_${t} ${CMAKE_CURRENT_SOURCE_DIR}/stream/${t}_test.cpp)
    target_link_libraries(test_sweep_${t} PRIVATE rigidsweep rigidsweep_config rigidsweep_util fmt::fmt nlohmann_json::nlohmann_json
                                                  GTest::gtest_main)
    target_compile_definitions(test_sweep_${t} PRIVATE RIGIDSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       RIGIDSWEEP_CLI="$<TARGET_FILE:rigidsweep_cli>")
    add_dependencies(test_sweep_${t} rigidsweep_cli)
  endforeach()
  gtest_discover_tests(test_sweep_stream TEST_PREFIX "sweep." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  gtest_discover_tests(test_sweep_stream_memory TEST_PREFIX "sweep." DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300 LABELS heavy RUN_SERIAL TRUE)
endif()
