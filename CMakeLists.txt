# Sky-Ear: acoustic search and rescue from drones. Top-level build.
cmake_minimum_required(VERSION 3.25)
project(skyear VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SKYEAR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SKYEAR_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SKYEAR_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# libFuzzer harnesses (tests/fuzz) instead of the test suite; needs clang. Preset `fuzz`.
option(SKYEAR_FUZZ "Build the libFuzzer harnesses (clang, with ASan + UBSan)" OFF)
# As whisper.cpp's GGML_NATIVE: tune for the build machine (AVX2/FMA here). Turn off to
# build binaries for other machines.
option(SKYEAR_NATIVE "Compile with -march=native" ON)

if(SKYEAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKYEAR_FUZZ needs clang (libFuzzer); use the `fuzz` preset")
  endif()
  set(SKYEAR_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(SKYEAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKYEAR_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(Torch REQUIRED)
# ALSA capture for skyear-onboard --alsa: on when libasound2-dev is there.
find_package(ALSA QUIET)
option(SKYEAR_ALSA "Live capture from ALSA devices in the runtime" ${ALSA_FOUND})
if(SKYEAR_ALSA AND NOT ALSA_FOUND)
  message(FATAL_ERROR "SKYEAR_ALSA is on but ALSA was not found (apt-get install libasound2-dev)")
endif()

include(cmake/SkyearTorch.cmake)
include(GNUInstallDirs)

configure_file(core/version.h.in ${CMAKE_BINARY_DIR}/generated/skyear/version.h @ONLY)

# The folder layout is the architecture: one folder, one job, one library.
add_subdirectory(core)       # errors, options/YAML, files, RNG, logging
add_subdirectory(audio)      # decode/encode, resample, level calibration
add_subdirectory(frontend)   # STFT, mel filterbank, log-Mel, patches
add_subdirectory(datasets)   # corpora, splits, mixer, test audio, synthetic corpus, feature store
add_subdirectory(sim)        # array scene and flight simulator: config, route, render, truth
add_subdirectory(model)      # the MAE (TorchScript module built from C++)
add_subdirectory(train)      # the trainer, its LibTorch dataset, checkpoints, sweep, launcher
add_subdirectory(calibrate)  # thresholds on held-out audio: test-audio sets, scoring, metrics, policies
add_subdirectory(baselines)  # band-energy detector, DCASE dense autoencoder
add_subdirectory(runtime)    # what flies: exported model, Sentinel, ring buffer, Responder, localiser
add_subdirectory(evaluation) # detection experiment, unseen corpus, flight evaluation, detect figure
add_subdirectory(export)     # calibrated checkpoint -> frozen TorchScript archive + metadata
add_subdirectory(apps)       # the `skyear` program and the flight program `skyear-onboard`

include(cmake/SkyEarInstall.cmake)  # cmake --install: the runtime as a package (find_package(SkyEar))

if(SKYEAR_FUZZ)
  add_subdirectory(tests/fuzz)
elseif(SKYEAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SKYEAR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
