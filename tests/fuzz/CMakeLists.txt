# libFuzzer harnesses, one per input path the toolkit reads from the field or from other
# people. With SKYEAR_FUZZ (preset `fuzz`: clang, ASan + UBSan) each links libFuzzer; in the
# normal build each links replay_main.cpp instead and ctest replays its seed corpus and the
# inputs of past findings (corpus/<name>/, regressions/<name>/), so they keep passing with gcc.
#
# Harnesses that need one torch-free file of a torch library (pose log, flight evaluation,
# export metadata) compile that file themselves, so the fuzz build never compiles LibTorch.
add_custom_target(skyear_fuzzers)

function(skyear_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp fuzz_util.cpp ${F_SOURCES})
  target_link_libraries(${name} PRIVATE skyear_core ${F_LIBS})
  target_compile_definitions(${name} PRIVATE SKYEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(skyear_fuzzers ${name})
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(found ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(SKYEAR_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${name} PRIVATE replay_main.cpp)
    set(dirs ${seeds})
    if(EXISTS ${found})
      list(APPEND dirs ${found})
    endif()
    add_test(NAME fuzz_replay.${name} COMMAND ${name} ${dirs})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz)
  endif()
endfunction()

set(SRC ${PROJECT_SOURCE_DIR})
skyear_fuzzer(csv_fuzzer)
skyear_fuzzer(manifest_fuzzer LIBS skyear_datasets)
skyear_fuzzer(config_fuzzer LIBS skyear_datasets)
skyear_fuzzer(audio_fuzzer LIBS skyear_audio)
skyear_fuzzer(pose_log_fuzzer SOURCES ${SRC}/runtime/pose_log.cpp ${SRC}/runtime/doa.cpp LIBS skyear_audio Eigen3::Eigen)
skyear_fuzzer(stream_input_fuzzer SOURCES ${SRC}/runtime/pose_stream.cpp ${SRC}/runtime/pose_log.cpp ${SRC}/runtime/doa.cpp
              ${SRC}/runtime/audio_source.cpp LIBS skyear_audio Eigen3::Eigen)
skyear_fuzzer(export_metadata_fuzzer SOURCES ${SRC}/runtime/export_metadata.cpp ${SRC}/runtime/adaptive_score.cpp
              LIBS skyear_frontend)
skyear_fuzzer(flight_evaluation_fuzzer SOURCES ${SRC}/evaluation/flight_evaluation.cpp LIBS Eigen3::Eigen)
