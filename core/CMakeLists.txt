# core: errors, typed options from YAML, atomic files, RNG, logging, process resources. No torch.
add_library(skyear_core allocator.cpp cpu_features.cpp csv.cpp files.cpp logging.cpp options.cpp parallel.cpp plot.cpp process_pool.cpp resources.cpp)
target_include_directories(skyear_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/skyear>)
target_link_libraries(skyear_core PUBLIC yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)
