# A project that uses an installed torqued as the README says: find_package + torqued::client.
cmake_minimum_required(VERSION 3.16)
project(torqued_consumer LANGUAGES CXX)
find_package(torqued CONFIG REQUIRED)
add_executable(gravity main.cpp)
target_compile_features(gravity PRIVATE cxx_std_17)
target_link_libraries(gravity PRIVATE torqued::client)
