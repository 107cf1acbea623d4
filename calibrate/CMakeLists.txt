# calibrate: threshold calibration, the detection experiment and its baselines, and the
# evaluation of simulated flights. The metric,
# threshold and band-energy code is torch-free; detectors that run networks include torch.
add_library(skyear_calibrate
  audio_set.cpp band_energy.cpp calibrator.cpp dense_autoencoder.cpp evaluator.cpp flight_evaluation.cpp gamma_fit.cpp
  mae_detector.cpp metrics.cpp scored_audio.cpp set_metrics.cpp threshold_policy.cpp)
target_link_libraries(skyear_calibrate PUBLIC skyear_core skyear_datasets skyear_model skyear_train Eigen3::Eigen)
skyear_torch_sources(skyear_calibrate calibrator.cpp dense_autoencoder.cpp evaluator.cpp mae_detector.cpp)
