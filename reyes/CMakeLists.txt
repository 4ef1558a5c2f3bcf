# The shipped OpenColorIO configuration, embedded as a string.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/ocio_config.ocio REYES_OCIO_CONFIG)
set(REYES_OCIO_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/reyes/ocio_config.h)
file(WRITE ${REYES_OCIO_HEADER}.in
    "// Generated from reyes/ocio_config.ocio.\n#pragma once\nnamespace reyes {\n"
    "inline constexpr const char* kShippedOcioConfig = R\"OCIO(${REYES_OCIO_CONFIG})OCIO\";\n}\n")
configure_file(${REYES_OCIO_HEADER}.in ${REYES_OCIO_HEADER} COPYONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ocio_config.ocio)

add_library(reyes_core
    attributes.cpp
    camera.cpp
    filters.cpp
    hider.cpp
    hider_resolve.cpp
    image.cpp
    image_bands.cpp
    math.cpp
    options.cpp
    overrides.cpp
    primvars.cpp
    procedural.cpp
    procedural_program.cpp
    renderer.cpp
    buckets.cpp
    grid_services.cpp
    grid_shading.cpp
    hit_shading.cpp
    photon_pass.cpp
    irradiance_driver.cpp
    shot_cache.cpp
    shot_pass.cpp
    outputs.cpp
    pass_depths.cpp
    passes.cpp
    primitive_binding.cpp
    render_stats.cpp
    geometry/blobby.cpp
    geometry/blobby_field.cpp
    geometry/curves.cpp
    geometry/patches.cpp
    geometry/polygons.cpp
    geometry/quadrics.cpp
    geometry/meshpatch.cpp
    geometry/nurbs.cpp
    geometry/patch.cpp
    geometry/subdiv.cpp
    geometry/teapot.cpp
    geometry/table.cpp
    scene.cpp
    scene_options.cpp
    search_path.cpp
    shader_library.cpp
    shader_layers.cpp
    preview_render.cpp
    ray_services.cpp
    vertex_radiance.cpp
    trace_scene.cpp
)
target_include_directories(reyes_core PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(reyes_core PUBLIC ribparse shading raytrace icache preview glm::glm TBB::tbb
                      PRIVATE OpenEXR::OpenEXR Imath::Imath OpenColorIO::OpenColorIO PNG::PNG TIFF::TIFF
                      OpenSubdiv::osdCPU)
target_compile_definitions(reyes_core PRIVATE REYES_VERSION_STRING="${PROJECT_VERSION}"
    REYES_SHADER_SOURCE_DIR="${PROJECT_SOURCE_DIR}/shading/shaders")

reyes_add_module_tests(NAME reyes_tests
    SOURCES overrides_test.cpp passes_test.cpp patch_test.cpp hider_test.cpp bucket_grid_test.cpp
        shot_cache_test.cpp image_bands_test.cpp light_shape_test.cpp
    LIBS reyes_core)
