add_library(reyes_cli cli.cpp progress.cpp)
target_include_directories(reyes_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(reyes_cli PUBLIC reyes_core)

add_executable(reyes reyes_main.cpp)
target_link_libraries(reyes PRIVATE reyes_cli reyes_core ribparse)
target_compile_definitions(reyes PRIVATE REYES_VERSION="${PROJECT_VERSION}")
# DynamicLoad plug-ins call the C binding (ribparse/c/ri.h): the executable exports it.
target_link_options(reyes PRIVATE "-Wl,--dynamic-list=${PROJECT_SOURCE_DIR}/ribparse/c/ri.dynlist")
# oneTBB's scalable allocator in place of glibc's malloc, for the whole process: a frame
# allocates dozens of vectors per grid over millions of grids from both threads, and the
# Sibenik benchmark runs about 10% faster with it (docs/irradiance.md). Not under sanitizers,
# which bring their own malloc.
option(REYES_TBBMALLOC "Link reyes with oneTBB's malloc replacement (tbbmalloc_proxy)" ON)
if(REYES_TBBMALLOC AND TARGET TBB::tbbmalloc_proxy AND NOT REYES_FUZZ
   AND NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
    # (--no-as-needed: nothing calls into the proxy by name; it must be loaded all the same.)
    target_link_libraries(reyes PRIVATE "-Wl,--push-state,--no-as-needed" TBB::tbbmalloc_proxy
                          "-Wl,--pop-state")
endif()

# Procedural plug-ins shipped with reyes, found by name from any scene.
foreach(plugin sphereflake furball)
    add_library(${plugin} MODULE procedurals/${plugin}.c)
    target_include_directories(${plugin} PRIVATE ${PROJECT_SOURCE_DIR}/ribparse/c)
    set_target_properties(${plugin} PROPERTIES PREFIX ""
        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/reyes/procedurals)
    target_link_libraries(${plugin} PRIVATE m)
    add_dependencies(reyes ${plugin})
endforeach()

reyes_add_module_tests(NAME apps_tests
    SOURCES cli_test.cpp
    LIBS reyes_cli)

add_executable(slc slc.cpp)
target_link_libraries(slc PRIVATE shading)

add_executable(icache_tool icache_tool.cpp)
target_link_libraries(icache_tool PRIVATE icache reyes_core)
set_target_properties(icache_tool PROPERTIES OUTPUT_NAME icache)

add_executable(photonmap_tool photonmap_tool.cpp)
target_link_libraries(photonmap_tool PRIVATE icache)
set_target_properties(photonmap_tool PROPERTIES OUTPUT_NAME photonmap)

add_executable(obj2rib obj2rib.cpp)

add_executable(exrdiff exrdiff.cpp)
target_link_libraries(exrdiff PRIVATE OpenEXR::OpenEXR Imath::Imath)

# reyes-submit: shots on a render farm (docs/farm.md). The engines sit behind farm/engine.h.
add_library(reyes_farm farm/process.cpp farm/local_engine.cpp farm/slurm_engine.cpp farm/shot_job.cpp)
target_include_directories(reyes_farm PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(reyes_submit reyes_submit.cpp)
target_link_libraries(reyes_submit PRIVATE reyes_farm)
set_target_properties(reyes_submit PROPERTIES OUTPUT_NAME reyes-submit)
add_dependencies(reyes_submit reyes)
