# GoogleTest suite, one file per unit, mirroring the source tree. Labels: `slow` (seconds
# or more), `python` (needs Debian's python3-torch/torchaudio/h5py as the reference peer),
# `devdata` (reads ../shared/data/dev).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(skyear_test_util STATIC test_util.cpp)
target_link_libraries(skyear_test_util PUBLIC skyear_core GTest::gtest)
target_compile_definitions(skyear_test_util PUBLIC
  SKYEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SKYEAR_DEV_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/dev"
  SKYEAR_BINARY="$<TARGET_FILE:skyear>")

# skyear_test(<path/name_test> LIBS <libs...> [LABELS <labels...>] [TORCH])
function(skyear_test path)
  cmake_parse_arguments(T "TORCH" "" "LIBS;LABELS" ${ARGN})
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${path}.cpp)
  target_link_libraries(${name} PRIVATE skyear_test_util GTest::gtest_main ${T_LIBS})
  if(T_TORCH)
    skyear_torch_sources(${name} ${path}.cpp)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

skyear_test(core/options_test LIBS skyear_core)
skyear_test(core/files_test LIBS skyear_core)
skyear_test(core/rng_test LIBS skyear_core)
skyear_test(core/parallel_test LIBS skyear_core)
skyear_test(audio/audio_file_test LIBS skyear_audio)
skyear_test(audio/resample_test LIBS skyear_audio)
skyear_test(audio/level_test LIBS skyear_audio)
skyear_test(frontend/mel_filterbank_test LIBS skyear_frontend)
skyear_test(frontend/real_fft_test LIBS skyear_frontend)
skyear_test(frontend/log_mel_test LIBS skyear_frontend skyear_audio LABELS python)
skyear_test(frontend/patchify_test LIBS skyear_frontend)
skyear_test(datasets/corpus_test LIBS skyear_datasets LABELS devdata)
skyear_test(datasets/mixer_test LIBS skyear_datasets LABELS devdata)
skyear_test(datasets/test_audio_test LIBS skyear_datasets LABELS devdata)
skyear_test(datasets/synth_corpus_test LIBS skyear_datasets)
skyear_test(datasets/feature_store_test LIBS skyear_datasets LABELS python)
skyear_test(datasets/torch_dataset_test LIBS skyear_datasets TORCH)
skyear_test(apps/skyear_cli_test LIBS skyear_core LABELS devdata)
add_dependencies(skyear_cli_test skyear)
skyear_test(model/mae_test LIBS skyear_model TORCH)
skyear_test(train/train_options_test LIBS skyear_train)
skyear_test(train/trainer_test LIBS skyear_train TORCH LABELS slow)
add_dependencies(trainer_test skyear)
