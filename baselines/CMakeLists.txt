# baselines: the detectors the MAE is measured against, behind calibrate's WindowDetector
# interface: the band-energy detector (torch-free) and the DCASE dense autoencoder with its
# own training loop.
add_library(skyear_baselines band_energy.cpp dense_autoencoder.cpp)
target_link_libraries(skyear_baselines PUBLIC skyear_core skyear_datasets skyear_calibrate)
skyear_torch_sources(skyear_baselines dense_autoencoder.cpp)
