# One GoogleTest binary per folder (tests mirror src/); a folder may add its own tests in a
# CMakeLists.txt of its own (CLI runs, Python read-back checks).
find_package(GTest REQUIRED)
include(GoogleTest)

# Debian's python3-gmsh / python3-meshio live under /usr/bin/python3, not a pyenv interpreter.
set(RIGIDSWEEP_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's gmsh and meshio modules")
set(RIGIDSWEEP_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR})

file(GLOB test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS test_dirs)
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir})
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(sources)
    set(target test_${dir})
    add_executable(${target} ${sources})
    # A folder's tests link only what its floor may see (config and apps see everything).
    if(TARGET rigidsweep_${dir})
      target_link_libraries(${target} PRIVATE rigidsweep_${dir})
    else()
      target_link_libraries(${target} PRIVATE rigidsweep rigidsweep_config)
    endif()
    target_link_libraries(${target} PRIVATE fmt::fmt GTest::gtest_main rigidsweep_util)
    if(dir STREQUAL "sweep" AND TARGET rigidsweep_gmsh)
      target_link_libraries(${target} PRIVATE rigidsweep_gmsh)
    endif()
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
      RIGIDSWEEP_TEST_DATA="${RIGIDSWEEP_TEST_DATA}"
      RIGIDSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      RIGIDSWEEP_BINARY_DIR="${PROJECT_BINARY_DIR}"
      RIGIDSWEEP_PYTHON="${RIGIDSWEEP_PYTHON}")
    gtest_discover_tests(${target} TEST_PREFIX "${dir}." DISCOVERY_TIMEOUT 60
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
