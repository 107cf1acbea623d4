# export: a calibrated checkpoint frozen into one TorchScript archive with metadata.
add_library(skyear_export exporter.cpp)
target_link_libraries(skyear_export PUBLIC skyear_core skyear_calibrate skyear_runtime skyear_train)
skyear_torch_sources(skyear_export exporter.cpp)
