add_library(shading
    grid_derivatives.cpp
)
target_include_directories(shading PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(shading PUBLIC glm::glm)

reyes_add_module_tests(NAME shading_tests
    SOURCES grid_derivatives_test.cpp
    LIBS shading)
