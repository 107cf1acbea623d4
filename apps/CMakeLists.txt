# apps: the command-line programs, thin layers over the libraries.
# skyear_apps_data: the global options, the exit codes and the torch-free data subcommands
# (synth-corpus, corpus, features), shared by `skyear` and `skyear-data`.
add_library(skyear_apps_data STATIC program.cpp cmd_data.cpp)
target_link_libraries(skyear_apps_data PUBLIC skyear_datasets skyear_core CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
# skyear: every subcommand.
add_executable(skyear skyear.cpp cmd_calibrate.cpp cmd_export.cpp cmd_flight.cpp cmd_localize.cpp cmd_mix.cpp cmd_runtime.cpp cmd_train.cpp)
target_link_libraries(skyear PRIVATE skyear_apps_data skyear_datasets skyear_sim skyear_train skyear_calibrate skyear_evaluation skyear_export skyear_runtime CLI11::CLI11 ${TORCH_LIBRARIES})
skyear_torch_sources(skyear cmd_localize.cpp cmd_runtime.cpp)
# skyear-data: the data subcommands that need no model, linked without LibTorch (no ~0.8 s
# of dynamic loading at start-up); a test reads its NEEDED entries.
add_executable(skyear-data skyear_data.cpp)
target_link_libraries(skyear-data PRIVATE skyear_apps_data)
# skyear-onboard: the flight program, linked against the runtime only (no training,
# calibration, HDF5 or Gloo).
add_executable(skyear-onboard skyear_onboard.cpp)
target_link_libraries(skyear-onboard PRIVATE skyear_runtime CLI11::CLI11 ${TORCH_LIBRARIES})
skyear_torch_sources(skyear-onboard skyear_onboard.cpp)
