add_library(preview
    cache_fill.cpp
    cpu_splatter.cpp
    gl_context.cpp
    gl_plane_renderer.cpp
    gl_splatter.cpp
    gl_visibility.cpp
    plane_sampler.cpp
    view.cpp
)
target_include_directories(preview PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(preview PUBLIC util icache glm::glm PRIVATE TBB::tbb OpenGL::OpenGL OpenGL::EGL)

reyes_add_module_tests(NAME preview_tests
    SOURCES splat_test.cpp
    LIBS preview TBB::tbb)
