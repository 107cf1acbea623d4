# runtime: what flies: the exported model, the streaming Sentinel, the ring buffer (the
# Responder to come).
# Links no training or calibration code.
add_library(skyear_runtime exported_model.cpp ring_buffer.cpp sentinel.cpp)
target_link_libraries(skyear_runtime PUBLIC skyear_core skyear_audio skyear_frontend Threads::Threads)
skyear_torch_sources(skyear_runtime exported_model.cpp sentinel.cpp)
