# Fuzzing (docs/FUZZING.md). One libFuzzer target per reader plus the deform front end.
#  - RIGIDSWEEP_FUZZ=ON (clang; preset `fuzz`): the libFuzzer binaries fuzz_<target> in
#    ${PROJECT_BINARY_DIR}/fuzz, run by scripts/fuzz.
#  - tests on: fuzz_replay_<target>, the same entry points without libFuzzer, and one ctest test per
#    target that replays the committed seed corpus and every reproducer in fuzz/regressions/<target>.
set(RIGIDSWEEP_FUZZ_TARGETS obj off msh vtk vtu handles sweep_spec deform step)

function(rigidsweep_fuzz_entry target src)
  target_sources(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${src})
  target_link_libraries(${target} PRIVATE rigidsweep rigidsweep_config)
  target_compile_definitions(${target} PRIVATE
    RIGIDSWEEP_FUZZ_EXAMPLES="${PROJECT_SOURCE_DIR}/examples")
endfunction()

if(RIGIDSWEEP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RIGIDSWEEP_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++ "
                        "or the `fuzz` preset")
  endif()
  foreach(t IN LISTS RIGIDSWEEP_FUZZ_TARGETS)
    add_executable(fuzz_${t})
    rigidsweep_fuzz_entry(fuzz_${t} fuzz_${t}.cpp)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endforeach()
  add_executable(fuzz_make_corpus make_corpus.cpp)
  target_link_libraries(fuzz_make_corpus PRIVATE rigidsweep)
  set_target_properties(fuzz_make_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endif()

if(RIGIDSWEEP_BUILD_TESTS)
  foreach(t IN LISTS RIGIDSWEEP_FUZZ_TARGETS)
    add_executable(fuzz_replay_${t} replay_main.cpp)
    rigidsweep_fuzz_entry(fuzz_replay_${t} fuzz_${t}.cpp)
    set(inputs)
    foreach(dir corpus/${t} regressions/${t})
      if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir})
        list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/${dir})
      endif()
    endforeach()
    add_test(NAME fuzz.replay.${t} COMMAND fuzz_replay_${t} ${inputs})
    set_tests_properties(fuzz.replay.${t} PROPERTIES LABELS fuzz)
  endforeach()
endif()
