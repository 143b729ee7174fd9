# cmake -DSOURCE=consumer -DPREFIX=<installed prefix> -DWORK=<scratch> -DCXX=.. [-DLAUNCHER=..]
#   [-DCXXFLAGS=.. -DLDFLAGS=..]
#   -P cmake_consumer.cmake: configures consumer/ against PREFIX only, builds it and runs it.
file(REMOVE_RECURSE ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endfunction()
run(${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK} -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX}
    -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER} -DCMAKE_PREFIX_PATH=${PREFIX}
    "-DCMAKE_CXX_FLAGS=${CXXFLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${LDFLAGS}"
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
# The package must come from the prefix, not from the build tree or the system.
file(STRINGS ${WORK}/CMakeCache.txt found REGEX "^rigidsweep_DIR:")
if(NOT found MATCHES "^rigidsweep_DIR:PATH=${PREFIX}/")
  message(FATAL_ERROR "find_package(rigidsweep) did not use ${PREFIX}: ${found}")
endif()
run(${CMAKE_COMMAND} --build ${WORK})
run(${WORK}/consumer)
