add_library(ribparse
    c_binding.cpp
    conditional.cpp
    declarations.cpp
    lexer.cpp
    params.cpp
    parser.cpp
    parser_read.cpp
    primvars.cpp
    request_args.cpp
    requests.cpp
    source.cpp
    validator.cpp
    writer.cpp
)
target_include_directories(ribparse PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ribparse PUBLIC util ZLIB::ZLIB)

reyes_add_module_tests(NAME ribparse_tests
    SOURCES lexer_test.cpp parser_test.cpp errors_test.cpp archive_test.cpp writer_test.cpp hostile_test.cpp
    LIBS ribparse)

if(REYES_FUZZ)
    add_executable(fuzz_ribparse fuzz/fuzz_ribparse.cpp)
    target_link_libraries(fuzz_ribparse PRIVATE ribparse)
    target_compile_options(fuzz_ribparse PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_ribparse PRIVATE -fsanitize=fuzzer)
endif()
