# util: below every other module (source locations, diagnostics, hashing, constants, the
# parallel vocabulary, stats counters). It includes nothing of the project.
add_library(util
    diagnostics.cpp
    file_replace.cpp
    stats.cpp
)
target_include_directories(util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(util PUBLIC TBB::tbb)

reyes_add_module_tests(NAME util_tests
    SOURCES stats_test.cpp util_test.cpp
    LIBS util)
