# Cross-module tests: the command-line contract, and RIB round trips over scenes/ and tests/.
reyes_add_module_tests(NAME integration_tests
    SOURCES cli_test.cpp roundtrip_test.cpp
    LIBS ribparse)
target_include_directories(integration_tests PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(integration_tests reyes)

# Image tests: scenes rendered in memory and compared with analytic answers.
reyes_add_module_tests(NAME render_tests
    SOURCES coverage_test.cpp output_test.cpp primitives_test.cpp procedural_test.cpp visibility_test.cpp
    LIBS reyes_core OpenEXR::OpenEXR TIFF::TIFF)
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR})
