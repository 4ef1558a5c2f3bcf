add_library(icache
    cache.cpp
    cache_file.cpp
    cache_merge.cpp
    hemisphere.cpp
    occlusion.cpp
    octree.cpp
    photon_map.cpp
    record.cpp
    temporal.cpp
)
target_include_directories(icache PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icache PUBLIC util glm::glm PRIVATE ZLIB::ZLIB)

reyes_add_module_tests(NAME icache_tests
    SOURCES cache_test.cpp cache_merge_test.cpp hemisphere_test.cpp photon_map_test.cpp temporal_test.cpp
    LIBS icache)
