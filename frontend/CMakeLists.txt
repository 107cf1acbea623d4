# frontend: STFT, mel filterbank, log-Mel, patches. Torch-free, used by datasets and runtime.
add_library(skyear_frontend frontend_options.cpp log_mel.cpp mel_filterbank.cpp patchify.cpp real_fft.cpp)
target_link_libraries(skyear_frontend PUBLIC skyear_core PRIVATE PkgConfig::FFTW3F)
