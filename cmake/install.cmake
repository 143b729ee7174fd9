# `cmake --install`: the library floors, the public headers, the CMake package
# (find_package(rigidsweep) -> rigidsweep::rigidsweep) and rigidsweep.pc. The CLI installs from
# apps/, the Python module from python/. Components: development (libraries, headers, package
# files), gmsh (the GPL outline mesher), cli, python. src/util/ is private and stays out.
include(CMakePackageConfigHelpers)

set(RIGIDSWEEP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rigidsweep
  CACHE STRING "Where `cmake --install` puts rigidsweepConfig.cmake (relative to the prefix)")

# Installed names: rigidsweep::mesh ... rigidsweep::config, and rigidsweep::rigidsweep for all
# floors up to the sweep.
set(floors mesh io quality deform sweep config)
foreach(floor IN LISTS floors)
  set_target_properties(rigidsweep_${floor} PROPERTIES EXPORT_NAME ${floor})
  add_library(rigidsweep::${floor} ALIAS rigidsweep_${floor})
endforeach()
list(TRANSFORM floors PREPEND rigidsweep_)
install(TARGETS ${floors} rigidsweep EXPORT rigidsweepTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT rigidsweepTargets NAMESPACE rigidsweep:: DESTINATION ${RIGIDSWEEP_INSTALL_CMAKEDIR}
  COMPONENT development)
# The outline mesher links the Gmsh SDK, which is GPL: whoever links rigidsweep::gmsh takes on
# the GPL. Its own export set, so that a prefix without it still loads the package.
if(TARGET rigidsweep_gmsh)
  set_target_properties(rigidsweep_gmsh PROPERTIES EXPORT_NAME gmsh)
  install(TARGETS rigidsweep_gmsh EXPORT rigidsweepGmshTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT gmsh
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT gmsh)
  install(EXPORT rigidsweepGmshTargets NAMESPACE rigidsweep:: DESTINATION ${RIGIDSWEEP_INSTALL_CMAKEDIR}
    COMPONENT gmsh)
endif()

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/rigidsweep DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  COMPONENT development FILES_MATCHING PATTERN "*.hpp")

# What the static libraries need at the consumer's link: these go into the config file as
# find_dependency() and into rigidsweep.pc as flags.
set(RIGIDSWEEP_CONFIG_OPENMP ${OpenMP_CXX_FOUND})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/rigidsweepConfig.cmake.in
  ${PROJECT_BINARY_DIR}/rigidsweepConfig.cmake INSTALL_DESTINATION ${RIGIDSWEEP_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rigidsweepConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rigidsweepConfig.cmake ${PROJECT_BINARY_DIR}/rigidsweepConfigVersion.cmake
  ${CMAKE_CURRENT_LIST_DIR}/FindCholmod.cmake DESTINATION ${RIGIDSWEEP_INSTALL_CMAKEDIR}
  COMPONENT development)

# ---- rigidsweep.pc: the same link line for `pkg-config --cflags --libs rigidsweep` -----------
# The libraries are static, so their own dependencies go into Libs (not Libs.private): CHOLMOD and
# Exodus have no .pc on Debian 12 and are written as -L/-l; fmt and Eigen come through Requires.
function(rigidsweep_pc_flag out lib)
  if(lib MATCHES "^-")
    set(flag "${lib}")
  elseif(IS_ABSOLUTE "${lib}")
    get_filename_component(dir "${lib}" DIRECTORY)
    get_filename_component(name "${lib}" NAME_WE)
    string(REGEX REPLACE "^lib" "" name "${name}")
    set(flag "-l${name}")
    if(NOT dir IN_LIST CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES)
      set(flag "-L${dir} ${flag}")
    endif()
  else()
    set(flag "-l${lib}")
  endif()
  set(${out} "${flag}" PARENT_SCOPE)
endfunction()
set(pc_deps ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
if(RIGIDSWEEP_WITH_EXODUS)
  list(APPEND pc_deps ${EXODUS_LIBRARY})
endif()
list(APPEND pc_deps -pthread ${CMAKE_DL_LIBS})
set(RIGIDSWEEP_PC_LIBS "")
foreach(lib IN LISTS pc_deps)
  rigidsweep_pc_flag(flag "${lib}")
  string(APPEND RIGIDSWEEP_PC_LIBS " ${flag}")
endforeach()
set(RIGIDSWEEP_PC_CFLAGS "")
if(OpenMP_CXX_FOUND)
  set(RIGIDSWEEP_PC_CFLAGS " ${OpenMP_CXX_FLAGS}")
  string(APPEND RIGIDSWEEP_PC_LIBS " ${OpenMP_CXX_FLAGS}")
endif()
# Relocatable: the prefix is found from the .pc's own folder, so --prefix at install time works.
file(RELATIVE_PATH RIGIDSWEEP_PC_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
string(REGEX REPLACE "/$" "" RIGIDSWEEP_PC_PREFIX "${RIGIDSWEEP_PC_PREFIX}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/rigidsweep.pc.in ${PROJECT_BINARY_DIR}/rigidsweep.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/rigidsweep.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
  COMPONENT development)
