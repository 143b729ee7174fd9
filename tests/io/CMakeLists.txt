# Extra io checks beyond the GoogleTest binary (tests/CMakeLists.txt builds test_io):
#  - io.readback.*: files written by rigidsweep are read back by Gmsh's and meshio's own readers;
#  - io.foreign.*:  files written by Gmsh and meshio are read by rigidsweep;
#  - io.vtkxml.*:   VTU files written by VTK itself (python3-vtk9) in every data mode are read.
# The Python checks use Debian's /usr/bin/python3 (python3-gmsh, python3-meshio, python3-netcdf4)
# and report "skipped" (exit 77) when a module is missing.
add_executable(io_write_samples ${CMAKE_CURRENT_SOURCE_DIR}/readback/write_samples.cpp)
target_link_libraries(io_write_samples PRIVATE rigidsweep_io fmt::fmt)

set(IO_SAMPLES ${CMAKE_CURRENT_BINARY_DIR}/io_samples)
add_test(NAME io.readback.write COMMAND io_write_samples ${IO_SAMPLES})
set_tests_properties(io.readback.write PROPERTIES FIXTURES_SETUP io_samples)
foreach(reader gmsh meshio)
  add_test(NAME io.readback.${reader}
    COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readback_${reader}.py ${IO_SAMPLES})
  set_tests_properties(io.readback.${reader} PROPERTIES FIXTURES_REQUIRED io_samples SKIP_RETURN_CODE 77
    TIMEOUT 60)
endforeach()

set(IO_FOREIGN ${CMAKE_CURRENT_BINARY_DIR}/io_foreign)
add_test(NAME io.foreign.make COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_foreign.py ${IO_FOREIGN})
set_tests_properties(io.foreign.make PROPERTIES FIXTURES_SETUP io_foreign SKIP_RETURN_CODE 77 TIMEOUT 60)
add_test(NAME io.foreign.read COMMAND test_io --gtest_filter=ForeignFiles.*)
set_tests_properties(io.foreign.read PROPERTIES FIXTURES_REQUIRED io_foreign
  ENVIRONMENT RIGIDSWEEP_FOREIGN_DIR=${IO_FOREIGN} TIMEOUT 60)

set(IO_VTKXML ${CMAKE_CURRENT_BINARY_DIR}/io_vtkxml)
add_test(NAME io.vtkxml.make COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_vtk_files.py ${IO_VTKXML})
set_tests_properties(io.vtkxml.make PROPERTIES FIXTURES_SETUP io_vtkxml SKIP_RETURN_CODE 77 TIMEOUT 120)
add_test(NAME io.vtkxml.read COMMAND test_io --gtest_filter=ForeignFiles.*)
set_tests_properties(io.vtkxml.read PROPERTIES FIXTURES_REQUIRED io_vtkxml
  ENVIRONMENT RIGIDSWEEP_FOREIGN_DIR=${IO_VTKXML} TIMEOUT 60)

# io.parts.*: partitioned output (.pvtu, partitioned MSH 4.1, Exodus Nemesis) read back by VTK's
# vtkXMLPUnstructuredGridReader, Gmsh (every piece merged into one model), meshio and netCDF4.
add_executable(io_write_parts ${CMAKE_CURRENT_SOURCE_DIR}/readback/write_parts.cpp)
target_link_libraries(io_write_parts PRIVATE rigidsweep_io fmt::fmt)
set(IO_PARTS ${CMAKE_CURRENT_BINARY_DIR}/io_parts)
add_test(NAME io.parts.write COMMAND io_write_parts ${IO_PARTS})
set_tests_properties(io.parts.write PROPERTIES FIXTURES_SETUP io_parts)
foreach(reader vtk gmsh meshio netcdf)
  add_test(NAME io.parts.${reader}
    COMMAND ${RIGIDSWEEP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readback_parts.py ${reader} ${IO_PARTS})
  set_tests_properties(io.parts.${reader} PROPERTIES FIXTURES_REQUIRED io_parts SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()
