add_library(reyes_core
    overrides.cpp
    stats.cpp
)
target_include_directories(reyes_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(reyes_core PUBLIC ribparse)

reyes_add_module_tests(NAME reyes_tests
    SOURCES stats_test.cpp overrides_test.cpp
    LIBS reyes_core)
