# The CAD sweep's end-to-end tests (test_gmsh, made from this folder's .cpp files by
# tests/CMakeLists.txt) check the mesh through Gmsh's own API: they link the Gmsh library itself.
# Without the Gmsh module the tests compile to a skip.
if(TARGET test_gmsh AND TARGET rigidsweep_gmsh AND GMSH_INCLUDE_DIR AND GMSH_LIBRARY)
  target_include_directories(test_gmsh PRIVATE ${GMSH_INCLUDE_DIR})
  target_link_libraries(test_gmsh PRIVATE ${GMSH_LIBRARY})
  target_compile_definitions(test_gmsh PRIVATE RIGIDSWEEP_TEST_GMSH_API=1)
endif()

# gmsh.names.generated: the fast path's names against Gmsh's labels on assemblies made at test
# time by examples/cad/make_cad_examples.py (a block with 100 pins through it, a 10 x 12 grid of
# separate pins; not committed).
if(TARGET test_gmsh AND TARGET rigidsweep_gmsh)
  set(CAD_GENERATED ${CMAKE_CURRENT_BINARY_DIR}/cad_generated)
  add_test(NAME gmsh.names.make
    COMMAND sh -c "rm -rf '${CAD_GENERATED}' && mkdir -p '${CAD_GENERATED}' && '${RIGIDSWEEP_PYTHON}' '${PROJECT_SOURCE_DIR}/examples/cad/make_cad_examples.py' '${CAD_GENERATED}/pins' --pins 100 >/dev/null && '${RIGIDSWEEP_PYTHON}' '${PROJECT_SOURCE_DIR}/examples/cad/make_cad_examples.py' '${CAD_GENERATED}' --grid 10 12 >/dev/null && mv '${CAD_GENERATED}/pins/pins_block_100.step' '${CAD_GENERATED}/' && rm -rf '${CAD_GENERATED}/pins'")
  set_tests_properties(gmsh.names.make PROPERTIES FIXTURES_SETUP cad_generated TIMEOUT 120)
  add_test(NAME gmsh.names.generated COMMAND test_gmsh --gtest_filter=CadNames.Generated*)
  set_tests_properties(gmsh.names.generated PROPERTIES FIXTURES_REQUIRED cad_generated
    ENVIRONMENT RIGIDSWEEP_CAD_GENERATED_DIR=${CAD_GENERATED} TIMEOUT 120)
endif()
