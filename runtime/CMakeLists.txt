# runtime: what flies: the exported model, the streaming Sentinel, the ring buffer, the
# Responder and its torch-free core (GCC-PHAT, DoA, pose log, ray intersection).
# Links no training or calibration code.
add_library(skyear_runtime adaptive_score.cpp export_metadata.cpp exported_model.cpp ring_buffer.cpp sentinel.cpp gcc_phat.cpp doa.cpp localizer.cpp
  pose_log.cpp responder.cpp search_pipeline.cpp)
target_link_libraries(skyear_runtime PUBLIC skyear_core skyear_audio skyear_frontend Eigen3::Eigen Threads::Threads)
skyear_torch_sources(skyear_runtime exported_model.cpp sentinel.cpp search_pipeline.cpp)
