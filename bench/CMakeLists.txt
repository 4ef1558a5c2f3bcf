# Benchmarks print figures; they are never part of the test pass/fail.
add_executable(ribparse_bench ribparse_bench.cpp)
target_link_libraries(ribparse_bench PRIVATE ribparse reyes_core)
