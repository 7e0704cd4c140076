# A project outside tridem's tree, using only the installed package.
cmake_minimum_required(VERSION 3.20)
project(tridem_consumer LANGUAGES CXX)
find_package(tridem 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tridem::tridem)
