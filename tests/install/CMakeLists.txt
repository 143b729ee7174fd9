# The installed package (cmake/install.cmake, cmake/packaging.cmake) and the public headers:
#   install.tree             `cmake --install` into a scratch prefix, and the files it must hold
#   install.cmake_consumer   consumer/ configured with find_package(rigidsweep), built and run
#   install.pkgconfig_consumer  the same main.cpp built with `pkg-config --cflags --libs rigidsweep`
#   install.python           the installed Python module imports from the prefix
#   install.headers_alone    every public header compiles on its own (rigidsweep_header_check)
#   install.header_hygiene   no detail:: names, fmt or src/ includes in a public header
#   install.deb              `cpack -G DEB`, its control data and contents, the CLI extracted and run
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(scripts ${CMAKE_CURRENT_SOURCE_DIR})
# The consumers are compiled the way the project is: same compiler, ccache if the build uses it,
# and the project's flags (a sanitizer build's libraries need the sanitizer at the consumer's link).
set(consumer_args -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DPREFIX=${prefix}
  -DCXX=${CMAKE_CXX_COMPILER} "-DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}"
  "-DCXXFLAGS=${CMAKE_CXX_FLAGS}" "-DLDFLAGS=${CMAKE_EXE_LINKER_FLAGS}")

# ---- every public header alone: one generated translation unit per header ----------------------
file(GLOB_RECURSE public_headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/include/rigidsweep/*.hpp)
set(header_units "")
foreach(header IN LISTS public_headers)
  string(MAKE_C_IDENTIFIER ${header} stem)
  set(unit ${CMAKE_CURRENT_BINARY_DIR}/headers/${stem}.cpp)
  # Twice: the second include checks the guard.
  file(CONFIGURE OUTPUT ${unit} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_units ${unit})
endforeach()
add_library(rigidsweep_header_check OBJECT ${header_units})
# Only what an installed consumer gets: the include folder and the public dependencies.
target_link_libraries(rigidsweep_header_check PRIVATE rigidsweep rigidsweep_config)
add_test(NAME install.headers_alone
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target rigidsweep_header_check)
add_test(NAME install.header_hygiene
  COMMAND ${CMAKE_COMMAND} -DINCLUDE=${PROJECT_SOURCE_DIR}/include -P ${scripts}/header_hygiene.cmake)

# ---- the install tree ------------------------------------------------------------------------
set(expected
  ${CMAKE_INSTALL_BINDIR}/rigidsweep
  ${CMAKE_INSTALL_INCLUDEDIR}/rigidsweep/deform/deformer.hpp
  ${CMAKE_INSTALL_INCLUDEDIR}/rigidsweep/enum_names.hpp
  ${RIGIDSWEEP_INSTALL_CMAKEDIR}/rigidsweepConfig.cmake
  ${RIGIDSWEEP_INSTALL_CMAKEDIR}/rigidsweepConfigVersion.cmake
  ${RIGIDSWEEP_INSTALL_CMAKEDIR}/rigidsweepTargets.cmake
  ${RIGIDSWEEP_INSTALL_CMAKEDIR}/FindCholmod.cmake
  ${CMAKE_INSTALL_LIBDIR}/pkgconfig/rigidsweep.pc)
foreach(floor mesh io quality deform sweep config)
  list(APPEND expected ${CMAKE_INSTALL_LIBDIR}/librigidsweep_${floor}.a)
endforeach()
if(TARGET rigidsweep_gmsh)
  list(APPEND expected ${CMAKE_INSTALL_LIBDIR}/librigidsweep_gmsh.a
    ${RIGIDSWEEP_INSTALL_CMAKEDIR}/rigidsweepGmshTargets.cmake)
endif()
if(TARGET rigidsweep_python)
  list(APPEND expected ${RIGIDSWEEP_PYTHON_INSTALL_DIR}/rigidsweep/__init__.py)
endif()
string(REPLACE ";" "|" expected "${expected}")
add_test(NAME install.tree
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DPREFIX=${prefix} "-DEXPECTED=${expected}"
          -P ${scripts}/install_tree.cmake)
set_tests_properties(install.tree PROPERTIES FIXTURES_SETUP rigidsweep_installed
  RESOURCE_LOCK rigidsweep_install_manifest)

add_test(NAME install.cmake_consumer
  COMMAND ${CMAKE_COMMAND} ${consumer_args} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cmake_consumer
          -P ${scripts}/cmake_consumer.cmake)
find_program(RIGIDSWEEP_PKG_CONFIG pkg-config)
if(RIGIDSWEEP_PKG_CONFIG)
  add_test(NAME install.pkgconfig_consumer
    COMMAND ${CMAKE_COMMAND} ${consumer_args} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/pkgconfig_consumer
            -DPKG_CONFIG=${RIGIDSWEEP_PKG_CONFIG} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
            -P ${scripts}/pkgconfig_consumer.cmake)
  set_tests_properties(install.pkgconfig_consumer PROPERTIES FIXTURES_REQUIRED rigidsweep_installed)
endif()
set_tests_properties(install.cmake_consumer PROPERTIES FIXTURES_REQUIRED rigidsweep_installed)
if(TARGET rigidsweep_python)
  add_test(NAME install.python
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${RIGIDSWEEP_PYTHON_INSTALL_DIR}
            ${RIGIDSWEEP_PYTHON} -c
            "import rigidsweep, sys; f = rigidsweep.__file__; print(f); sys.exit(0 if f.startswith('${prefix}/') else 1)")
  set_tests_properties(install.python PROPERTIES FIXTURES_REQUIRED rigidsweep_installed)
endif()

# ---- the .deb --------------------------------------------------------------------------------
find_program(RIGIDSWEEP_DPKG_DEB dpkg-deb)
if(RIGIDSWEEP_DPKG_DEB)
  add_test(NAME install.deb
    COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/deb
            -DCPACK=${CMAKE_CPACK_COMMAND} -DDPKG_DEB=${RIGIDSWEEP_DPKG_DEB}
            -DVERSION=${PROJECT_VERSION} -P ${scripts}/deb.cmake)
  set_tests_properties(install.deb PROPERTIES LABELS "install;package" TIMEOUT 600
    RESOURCE_LOCK rigidsweep_install_manifest)
endif()

get_property(install_tests DIRECTORY PROPERTY TESTS)
list(REMOVE_ITEM install_tests install.deb)
set_tests_properties(${install_tests} PROPERTIES LABELS install TIMEOUT 600)
