# huge_pages_test.cpp checks the SuiteSparse allocator functions the library installs.
target_link_libraries(test_deform PRIVATE Cholmod::Cholmod)
