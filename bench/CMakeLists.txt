# Benchmarks: measured, never asserted. CGAL (GPL) may be used here and nowhere else.
file(GLOB RIGIDSWEEP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS RIGIDSWEEP_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "cgal")
    continue()  # added below when CGAL is present
  endif()
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE rigidsweep rigidsweep_config rigidsweep_util fmt::fmt)
  set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()

# bench_speed_vs_cgal: CGAL's Surface_mesh_deformation against rigidsweep. Optional: without
# CGAL (Debian's libcgal-dev, header-only) or with -DRIGIDSWEEP_WITH_CGAL=OFF it is simply not built.
if(RIGIDSWEEP_WITH_CGAL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/speed_vs_cgal.cpp)
  find_package(CGAL QUIET)
  if(CGAL_FOUND)
    include(CGAL_Eigen3_support OPTIONAL)  # CGAL::Eigen3_support defines CGAL_EIGEN3_ENABLED
    add_executable(bench_speed_vs_cgal ${CMAKE_CURRENT_SOURCE_DIR}/speed_vs_cgal.cpp)
    target_link_libraries(bench_speed_vs_cgal PRIVATE rigidsweep rigidsweep_util fmt::fmt CGAL::CGAL)
    if(TARGET CGAL::Eigen3_support)
      target_link_libraries(bench_speed_vs_cgal PRIVATE CGAL::Eigen3_support)
    else()
      target_compile_definitions(bench_speed_vs_cgal PRIVATE CGAL_EIGEN3_ENABLED)
    endif()
    set_target_properties(bench_speed_vs_cgal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
    message(STATUS "CGAL ${CGAL_VERSION}: building bench_speed_vs_cgal")
  else()
    message(STATUS "CGAL not found: bench_speed_vs_cgal is not built")
  endif()
endif()
