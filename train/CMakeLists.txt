# train: the MAE trainer (online mixing, AdamW, validation, atomic resumable checkpoints),
# data-parallel over c10d/Gloo, and the local launcher.
add_library(skyear_train checkpoint.cpp checkpoint_state.cpp distributed.cpp distributed_env.cpp launch.cpp optimizer.cpp
  sweep.cpp torch_dataset.cpp train_options.cpp trainer.cpp)
# skyear_runtime for the CPU precision choice and autocast scope the Sentinel's scoring uses too.
target_link_libraries(skyear_train PUBLIC skyear_core skyear_datasets skyear_model skyear_runtime)
skyear_torch_sources(skyear_train checkpoint.cpp distributed.cpp optimizer.cpp torch_dataset.cpp trainer.cpp)
