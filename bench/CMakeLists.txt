# Google Benchmark programs (performance lives here, never in timed unit tests).
find_package(benchmark REQUIRED)
add_executable(frontend_bench frontend_bench.cpp)
target_link_libraries(frontend_bench PRIVATE skyear_frontend benchmark::benchmark)
