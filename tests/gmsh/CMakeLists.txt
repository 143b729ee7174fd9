# The CAD sweep's end-to-end tests (test_gmsh, made from this folder's .cpp files by
# tests/CMakeLists.txt) check the mesh through Gmsh's own API: they link the Gmsh library itself.
# Without the Gmsh module the tests compile to a skip.
if(TARGET test_gmsh AND TARGET rigidsweep_gmsh AND GMSH_INCLUDE_DIR AND GMSH_LIBRARY)
  target_include_directories(test_gmsh PRIVATE ${GMSH_INCLUDE_DIR})
  target_link_libraries(test_gmsh PRIVATE ${GMSH_LIBRARY})
  target_compile_definitions(test_gmsh PRIVATE RIGIDSWEEP_TEST_GMSH_API=1)
endif()
