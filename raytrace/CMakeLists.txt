add_library(raytrace
    ray_offset.cpp
    scene.cpp
)
target_include_directories(raytrace PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(raytrace PUBLIC util glm::glm PRIVATE embree TBB::tbb)

reyes_add_module_tests(NAME raytrace_tests
    SOURCES scene_test.cpp
    LIBS raytrace TBB::tbb)
