add_library(shading
    compiler.cpp
    grid_derivatives.cpp
    shadeops_geometry.cpp
    shadeops_lighting.cpp
    shadeops_math.cpp
    shadeops_message.cpp
    shadeops_noise.cpp
    shadeops_string.cpp
    shadeops_texture.cpp
    sl_ast.cpp
    sl_codegen.cpp
    sl_codegen_expressions.cpp
    sl_codegen_statements.cpp
    sl_disassemble.cpp
    sl_lexer.cpp
    sl_parser.cpp
    sl_preprocessor.cpp
    sl_shader.cpp
    texture.cpp
    texture_filter.cpp
    vm.cpp
)
target_include_directories(shading PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(shading PUBLIC util glm::glm PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG TIFF::TIFF JPEG::JPEG)

reyes_add_module_tests(NAME shading_tests
    SOURCES grid_derivatives_test.cpp sl_parser_test.cpp vm_test.cpp texture_filter_test.cpp builtins_test.cpp
            sl_compat_test.cpp stdlib_compat_test.cpp
    LIBS shading)

if(REYES_FUZZ)
    add_executable(fuzz_sl fuzz/fuzz_sl.cpp)
    target_link_libraries(fuzz_sl PRIVATE shading)
    target_compile_options(fuzz_sl PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_sl PRIVATE -fsanitize=fuzzer)
endif()

# The shipped shader library, where an installed reyes finds it: share/reyes/shaders beside bin.
# CONFIGURE_DEPENDS: a shader added to shaders/ reaches existing build folders too.
file(GLOB REYES_SHIPPED_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.sl)
foreach(shader ${REYES_SHIPPED_SHADERS})
    get_filename_component(name ${shader} NAME)
    configure_file(${shader} ${CMAKE_BINARY_DIR}/share/reyes/shaders/${name} COPYONLY)
endforeach()
