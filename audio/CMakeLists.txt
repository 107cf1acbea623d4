# audio: decode/encode (libsndfile), resample (libsoxr), crossfades, levels and propagation, array config.
add_library(skyear_audio array.cpp audio_file.cpp crossfade.cpp level.cpp resample.cpp)
target_link_libraries(skyear_audio PUBLIC skyear_core PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR)
