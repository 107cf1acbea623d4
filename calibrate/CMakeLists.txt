# calibrate: threshold calibration of a trained model on held-out audio: the labelled
# test-audio sets, window scoring (the WindowDetector interface and the MAE behind it),
# ROC AUC / pAUC and set metrics, the threshold policies. Metric and threshold code is
# torch-free.
add_library(skyear_calibrate
  audio_set.cpp calibrator.cpp error_statistics.cpp gamma_fit.cpp
  mae_detector.cpp metrics.cpp score_file.cpp scored_audio.cpp scoring_cost.cpp set_metrics.cpp threshold_policy.cpp)
target_link_libraries(skyear_calibrate PUBLIC skyear_core skyear_datasets skyear_model skyear_train skyear_runtime Eigen3::Eigen)
skyear_torch_sources(skyear_calibrate calibrator.cpp mae_detector.cpp)
