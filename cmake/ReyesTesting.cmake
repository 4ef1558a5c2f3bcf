# reyes_add_module_tests(NAME module_tests SOURCES a_test.cpp ... LIBS lib ...)
# One Catch2 executable per module; every TEST_CASE becomes its own CTest test.
if(REYES_TESTS)
    enable_testing()
    list(APPEND CMAKE_MODULE_PATH "${Catch2_DIR}")
    include(Catch)
endif()

function(reyes_add_module_tests)
    if(NOT REYES_TESTS)
        return()
    endif()
    cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS" ${ARGN})
    add_executable(${T_NAME} ${T_SOURCES})
    target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} Catch2::Catch2WithMain)
    target_compile_definitions(${T_NAME} PRIVATE
        REYES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        REYES_BINARY_DIR="${PROJECT_BINARY_DIR}")
    catch_discover_tests(${T_NAME} WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                         PROPERTIES TIMEOUT 600)
endfunction()
