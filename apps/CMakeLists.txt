# apps: the one command-line program, `skyear`, a thin layer over the libraries.
add_executable(skyear skyear.cpp cmd_calibrate.cpp cmd_data.cpp cmd_export.cpp cmd_flight.cpp cmd_localize.cpp cmd_runtime.cpp cmd_train.cpp)
target_link_libraries(skyear PRIVATE skyear_datasets skyear_sim skyear_train skyear_calibrate skyear_evaluation skyear_export skyear_runtime CLI11::CLI11 ${TORCH_LIBRARIES})
skyear_torch_sources(skyear cmd_localize.cpp cmd_runtime.cpp)
# skyear-onboard: the flight program, linked against the runtime only (no training,
# calibration, HDF5 or Gloo).
add_executable(skyear-onboard skyear_onboard.cpp)
target_link_libraries(skyear-onboard PRIVATE skyear_runtime CLI11::CLI11 ${TORCH_LIBRARIES})
skyear_torch_sources(skyear-onboard skyear_onboard.cpp)
