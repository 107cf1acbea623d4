# runtime: what flies. Links no training or calibration code.
add_library(skyear_runtime ring_buffer.cpp)
target_link_libraries(skyear_runtime PUBLIC skyear_core Threads::Threads)
