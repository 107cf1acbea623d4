# A flight-software consumer of the installed runtime:
#   cmake -S examples/onboard -B build-example -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.25)
project(skyear_onboard_example LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(SkyEar 0.1 REQUIRED)
add_executable(onboard_example main.cpp)
target_link_libraries(onboard_example PRIVATE SkyEar::runtime)
