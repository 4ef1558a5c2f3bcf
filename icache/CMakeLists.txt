add_library(icache
    hemisphere.cpp
)
target_include_directories(icache PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icache PUBLIC glm::glm)

reyes_add_module_tests(NAME icache_tests
    SOURCES hemisphere_test.cpp
    LIBS icache)
