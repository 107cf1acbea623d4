# datasets: corpora and splits, audio pools, training mixer, test-audio generator, synthetic
# corpus, HDF5 feature store. Torch-free (the trainer's LibTorch dataset is train/torch_dataset).
add_library(skyear_datasets
  audio_pool.cpp corpus.cpp corpus_report.cpp data_config.cpp feature_extraction.cpp feature_store.cpp hdf5_util.cpp
  foreground.cpp mixer.cpp synth_corpus.cpp test_audio.cpp test_audio_set.cpp)
target_link_libraries(skyear_datasets PUBLIC skyear_core skyear_audio skyear_frontend HDF5::HDF5 Eigen3::Eigen)
