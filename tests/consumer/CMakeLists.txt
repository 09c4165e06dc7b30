# A project outside glass's tree, built against an installed glass (tests/test_install.sh).
cmake_minimum_required(VERSION 3.18)
project(glass_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(glass 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE glass::core glass::vae)
