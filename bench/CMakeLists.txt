# Google Benchmark programs (performance lives here, never in timed unit tests).
find_package(benchmark REQUIRED)
add_executable(frontend_bench frontend_bench.cpp)
target_link_libraries(frontend_bench PRIVATE skyear_frontend benchmark::benchmark)

add_executable(train_bench train_bench.cpp tuned_allocator_main.cpp)
target_link_libraries(train_bench PRIVATE skyear_train benchmark::benchmark)
target_compile_definitions(train_bench PRIVATE SKYEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
skyear_torch_sources(train_bench train_bench.cpp)

add_executable(sentinel_bench sentinel_bench.cpp tuned_allocator_main.cpp)
target_link_libraries(sentinel_bench PRIVATE skyear_runtime benchmark::benchmark)
skyear_torch_sources(sentinel_bench sentinel_bench.cpp)

add_executable(responder_bench responder_bench.cpp)
target_link_libraries(responder_bench PRIVATE skyear_runtime benchmark::benchmark)
