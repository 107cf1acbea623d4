# runtime: what flies: the exported model, the streaming Sentinel, the ring buffer, the
# Responder and its torch-free core (GCC-PHAT, DoA, pose log, ray intersection), and the
# onboard inputs and outputs (audio sources, streamed poses, the event log). Links no
# training or calibration code; installed as SkyEar::runtime (cmake/SkyEarInstall.cmake).
add_library(skyear_runtime adaptive_score.cpp export_metadata.cpp exported_model.cpp ring_buffer.cpp sentinel.cpp gcc_phat.cpp doa.cpp localizer.cpp ray_consensus.cpp
  pose_log.cpp responder.cpp search_pipeline.cpp audio_source.cpp event_log.cpp pose_stream.cpp score_precision.cpp)
target_link_libraries(skyear_runtime PUBLIC skyear_core skyear_audio skyear_frontend Eigen3::Eigen Threads::Threads)
skyear_torch_sources(skyear_runtime exported_model.cpp sentinel.cpp search_pipeline.cpp score_precision.cpp)
set_target_properties(skyear_runtime PROPERTIES EXPORT_NAME runtime)
# Live capture (skyear-onboard --alsa) where the ALSA headers are installed (libasound2-dev).
if(SKYEAR_ALSA)
  target_compile_definitions(skyear_runtime PRIVATE SKYEAR_HAVE_ALSA)
  target_link_libraries(skyear_runtime PRIVATE ALSA::ALSA)
endif()
