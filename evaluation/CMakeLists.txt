# evaluation: the detection experiment (models and baselines on held-out test audio), the
# recordings a model has never met, the flight evaluation of a run's events against a
# simulated flight's truth, directions from another DoA system through the toolkit's localiser
# (skyear localize), and detect's score-timeline figure.
add_library(skyear_evaluation evaluate_options.cpp evaluator.cpp snr_curve.cpp unseen_corpus.cpp flight_evaluation.cpp detection_plot.cpp
  direction_localization.cpp sweep_evaluation.cpp)
target_link_libraries(skyear_evaluation PUBLIC skyear_core skyear_datasets skyear_calibrate skyear_baselines skyear_train
  skyear_runtime Eigen3::Eigen)
skyear_torch_sources(skyear_evaluation evaluator.cpp detection_plot.cpp direction_localization.cpp)
