# rigidsweep-mpi (docs/MPI.md): the CAD sweep of an assembly across MPI ranks. Built when CMake
# finds MPI for C++ (Debian: libopenmpi-dev) and the Gmsh module is on.
add_executable(rigidsweep_mpi main.cpp part.cpp quality_merge.cpp serialize.cpp ${PROJECT_SOURCE_DIR}/apps/cad_cli.cpp
  ${PROJECT_SOURCE_DIR}/apps/cli_common.cpp)
set_target_properties(rigidsweep_mpi PROPERTIES OUTPUT_NAME rigidsweep-mpi
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(rigidsweep_mpi PRIVATE rigidsweep rigidsweep_config rigidsweep_gmsh rigidsweep_util
  MPI::MPI_CXX fmt::fmt nlohmann_json::nlohmann_json)
if(TARGET CLI11::CLI11)
  target_link_libraries(rigidsweep_mpi PRIVATE CLI11::CLI11)
endif()
target_compile_definitions(rigidsweep_mpi PRIVATE RIGIDSWEEP_VERSION="${PROJECT_VERSION}")
install(TARGETS rigidsweep_mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
