# sim: the array scene (moving array, fractional delays, the three kinds of source) and the
# flight simulator split by job: config loading, route planning, rendering, ground truth.
# Torch-free.
add_library(skyear_sim array_scene.cpp flight_config.cpp flight_plan.cpp flight_render.cpp flight_truth.cpp flight.cpp)
target_link_libraries(skyear_sim PUBLIC skyear_core skyear_audio skyear_datasets Eigen3::Eigen)
