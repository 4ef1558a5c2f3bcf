# Cross-module tests: the command-line contract, and RIB round trips over scenes/ and tests/.
reyes_add_module_tests(NAME integration_tests
    SOURCES cli_test.cpp realworld_cli_test.cpp roundtrip_test.cpp temporal_test.cpp
    LIBS reyes_core ribparse icache OpenEXR::OpenEXR)
target_include_directories(integration_tests PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(integration_tests reyes obj2rib icache_tool photonmap_tool exrdiff)

# Image tests: scenes rendered in memory and compared with analytic answers.
reyes_add_module_tests(NAME render_tests
    SOURCES blobby_test.cpp coverage_test.cpp csg_test.cpp gi_test.cpp hair_test.cpp output_test.cpp primitives_test.cpp procedural_test.cpp irradiance_test.cpp plane_sampling_test.cpp preview_test.cpp realworld_test.cpp shading_render_test.cpp trace_render_test.cpp trace_test.cpp visibility_test.cpp defects_test.cpp
    LIBS reyes_core OpenEXR::OpenEXR TIFF::TIFF JPEG::JPEG)
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR})
# The DynamicLoad tests load plug-ins into the test executable: it exports the C binding too.
target_link_options(render_tests PRIVATE "-Wl,--dynamic-list=${PROJECT_SOURCE_DIR}/ribparse/c/ri.dynlist")
add_library(test_plugin MODULE plugins/test_plugin.c)
target_include_directories(test_plugin PRIVATE ${PROJECT_SOURCE_DIR}/ribparse/c)
set_target_properties(test_plugin PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/plugins)
add_dependencies(render_tests test_plugin sphereflake)
target_compile_definitions(render_tests PRIVATE
    REYES_TEST_PLUGINS="${CMAKE_BINARY_DIR}/tests/plugins"
    REYES_SHIPPED_PLUGINS="${CMAKE_BINARY_DIR}/lib/reyes/procedurals")

# The sources themselves: the module layering (leaves include only util), and clang-format on
# every line changed since .ci/format-base (CI installs clang-format; a tarball has no history).
add_test(NAME source_layers COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_layers.sh)
find_program(REYES_CLANG_FORMAT clang-format)
if(REYES_CLANG_FORMAT AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
    add_test(NAME format_of_changed_lines COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
endif()

# Data-driven image tests: a folder of tests/render/ each (scene, test.cfg, reference), run by
# render_case, one CTest test per folder.
if(REYES_TESTS)
    add_executable(render_case render_case.cpp)
    target_include_directories(render_case PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(render_case PRIVATE reyes_core OpenEXR::OpenEXR)
    file(GLOB REYES_RENDER_CASES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*/test.cfg)
    foreach(cfg ${REYES_RENDER_CASES})
        get_filename_component(dir ${cfg} DIRECTORY)
        get_filename_component(name ${dir} NAME)
        add_test(NAME "render case ${name}" COMMAND render_case ${dir})
        set_tests_properties("render case ${name}" PROPERTIES TIMEOUT 600)
    endforeach()
endif()

# The farm end to end (reyes-submit): the local process pool, and a one-node Slurm cluster the
# test starts itself (scripts/setup.sh installs slurm-wlm and munge).
if(REYES_TESTS)
    foreach(engine local slurm)
        add_test(NAME farm_${engine}
                 COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/farm/farm_test.sh ${engine} ${CMAKE_BINARY_DIR}/bin)
        set_tests_properties(farm_${engine} PROPERTIES TIMEOUT 300 RUN_SERIAL FALSE)
    endforeach()
endif()
