# The CMake consumer of the installed client library: find_package(envmapd_client) alone.
cmake_minimum_required(VERSION 3.25)
project(envmapd_consumer LANGUAGES CXX)
find_package(envmapd_client 0.4 REQUIRED)  # 0.x: the same minor version only (client/CMakeLists.txt)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE envmapd::client)
