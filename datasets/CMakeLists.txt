# datasets: corpora, audio pools, training mixer, test-audio generator, synthetic corpus,
# HDF5 feature store, LibTorch datasets, the array scene / flight simulator. Only torch_dataset.cpp includes torch.
add_library(skyear_datasets
  array_scene.cpp audio_pool.cpp corpus.cpp corpus_report.cpp data_config.cpp feature_extraction.cpp flight.cpp
  feature_store.cpp hdf5_util.cpp mixer.cpp synth_corpus.cpp test_audio.cpp test_audio_set.cpp torch_dataset.cpp)
target_link_libraries(skyear_datasets PUBLIC skyear_core skyear_audio skyear_frontend HDF5::HDF5 Eigen3::Eigen)
skyear_torch_sources(skyear_datasets torch_dataset.cpp)
