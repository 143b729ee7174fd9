# cmake -DSOURCE=consumer -DPREFIX=<installed prefix> -DLIBDIR=lib -DWORK=<scratch> -DCXX=..
#   -DPKG_CONFIG=.. [-DLAUNCHER=.. -DCXXFLAGS=.. -DLDFLAGS=..] -P pkgconfig_consumer.cmake:
# builds consumer/main.cpp with `c++ main.cpp $(pkg-config --cflags --libs rigidsweep)` and runs it.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(ENV{PKG_CONFIG_PATH} ${PREFIX}/${LIBDIR}/pkgconfig)
execute_process(COMMAND ${PKG_CONFIG} --cflags --libs rigidsweep OUTPUT_VARIABLE flags
  RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config --cflags --libs rigidsweep failed (${rc})")
endif()
message("pkg-config --cflags --libs rigidsweep: ${flags}")
separate_arguments(flags UNIX_COMMAND "${flags}")
separate_arguments(project_flags UNIX_COMMAND "${CXXFLAGS} ${LDFLAGS}")
execute_process(COMMAND ${LAUNCHER} ${CXX} -std=c++20 -O2 ${project_flags} ${SOURCE}/main.cpp ${flags}
                        -o ${WORK}/consumer
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compiling the consumer with the pkg-config flags failed (${rc})")
endif()
execute_process(COMMAND ${WORK}/consumer RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed (${rc})")
endif()
