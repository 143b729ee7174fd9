# The Python module `rigidsweep` (pybind11), built for RIGIDSWEEP_PYTHON (Debian's /usr/bin/python3,
# where python3-numpy lives; never a pyenv interpreter). The package lands in
# <build>/python/rigidsweep/, so PYTHONPATH=<build>/python imports it (docs/PYTHON.md).
# Without pybind11 or the interpreter's headers it is skipped with a message.
# A sanitizer build's module cannot be loaded by an uninstrumented interpreter (the runtime must
# come first), and the interpreter's own allocations would fail the leak check: skip it there.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=")
  message(STATUS "Python bindings disabled in a sanitizer build (CMAKE_CXX_FLAGS has -fsanitize=)")
  set(RIGIDSWEEP_WITH_PYTHON OFF PARENT_SCOPE)
  return()
endif()
set(Python_EXECUTABLE ${RIGIDSWEEP_PYTHON})
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python bindings disabled: need pybind11-dev and the headers of ${RIGIDSWEEP_PYTHON} "
                 "(python3-dev)")
  set(RIGIDSWEEP_WITH_PYTHON OFF PARENT_SCOPE)
  return()
endif()
message(STATUS "Python bindings: ${Python_EXECUTABLE} ${Python_VERSION}, pybind11 ${pybind11_VERSION}")

file(GLOB RIGIDSWEEP_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO (the static libraries are not built for it) and no stripping.
pybind11_add_module(rigidsweep_python MODULE NO_EXTRAS ${RIGIDSWEEP_PYTHON_SOURCES})
set(RIGIDSWEEP_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/rigidsweep)
set_target_properties(rigidsweep_python PROPERTIES OUTPUT_NAME _rigidsweep
  LIBRARY_OUTPUT_DIRECTORY ${RIGIDSWEEP_PYTHON_PACKAGE_DIR})
target_link_libraries(rigidsweep_python PRIVATE rigidsweep rigidsweep_config rigidsweep_util fmt::fmt)
# The outline mesher (GPL) only when the build has it, as the CLI does.
if(TARGET rigidsweep_gmsh)
  target_link_libraries(rigidsweep_python PRIVATE rigidsweep_gmsh)
endif()
target_compile_definitions(rigidsweep_python PRIVATE RIGIDSWEEP_VERSION="${PROJECT_VERSION}")
# The static libraries' symbols stay inside the module.
target_link_options(rigidsweep_python PRIVATE -Wl,--exclude-libs,ALL)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/rigidsweep/__init__.py ${RIGIDSWEEP_PYTHON_PACKAGE_DIR}/__init__.py
  COPYONLY)

# `cmake --install`: into the interpreter's site folder under the install prefix
# (e.g. /usr/local/lib/python3.11/dist-packages on Debian), or RIGIDSWEEP_PYTHON_INSTALL_DIR.
set(RIGIDSWEEP_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where `cmake --install` puts the rigidsweep package (relative to the install prefix)")
install(TARGETS rigidsweep_python LIBRARY DESTINATION ${RIGIDSWEEP_PYTHON_INSTALL_DIR}/rigidsweep
  COMPONENT python)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/rigidsweep/__init__.py
  DESTINATION ${RIGIDSWEEP_PYTHON_INSTALL_DIR}/rigidsweep COMPONENT python)
