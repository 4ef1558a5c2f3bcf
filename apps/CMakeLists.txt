add_library(reyes_cli cli.cpp progress.cpp)
target_include_directories(reyes_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(reyes_cli PUBLIC reyes_core)

add_executable(reyes reyes_main.cpp)
target_link_libraries(reyes PRIVATE reyes_cli reyes_core ribparse)
target_compile_definitions(reyes PRIVATE REYES_VERSION="${PROJECT_VERSION}")

reyes_add_module_tests(NAME apps_tests
    SOURCES cli_test.cpp
    LIBS reyes_cli)
