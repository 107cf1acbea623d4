# model: the MAE as a TorchScript module built from C++ (trained, checkpointed, exported).
add_library(skyear_model mae.cpp mae_options.cpp)
target_link_libraries(skyear_model PUBLIC skyear_core skyear_frontend)
skyear_torch_sources(skyear_model mae.cpp)
